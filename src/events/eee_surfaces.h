// Identification of EEE discontinuity surfaces and their insertion into the receiver meshes
// (paper §3.3.1, §3.3.2, Table 2). Seen from a point P on such a surface, three projected lines
// meet inside the emitter (NOTES §2): an emitter edge E and two scene edges e1', e2' (E_eEE), or
// three scene edges (non-emitter EEE).
//
// E_eEE (§3.3.1): after the emitter EV events are in the meshes, a mesh vertex tagged by the two
// EV wedges (s, e1) and (s, e2) of one emitter vertex s, with e1 and e2 skew and not adjacent,
// lies on the line from s through e1 and e2: the first ruling of the quadrics {E, e1, e2} of the
// two emitter edges E at s. Each such triple is cast (events/eee_cast.h); the conic starts at
// the tagged vertex (the mesh joins it there) and ends at the vertex of the edge's other end, or
// wherever the visibility sweep clips it (an occluder, the end of the valid region).
//
// Non-emitter EEE (§3.3.2): for each shadow edge e (a convex or boundary edge in front of the
// emitter that is a silhouette seen from some point of it), the volume between e and the
// emitter (the convex hull of both) is traced through the voxel grid; the shadow edges of the
// polygons met that are not outside the volume, not parallel to e and not touching it are the
// examined edges (Table 2's EEE k); each pair of them with e gives a quadric, culled when the
// emitter lies on one side of it (all emitter vertices with one sign in Eq. 2 and no emitter edge
// crossing it — the paper's cull, made exact for conics that enter and leave through one edge),
// else kept when the valid part of the quadric meets the emitter polygon.
#pragma once
#include <functional>
#include <vector>

#include "events/eee_cast.h"
#include "mesh/receiver_mesh.h"

namespace penumbra {

struct EeeCounts {
  // E_eEE: mesh vertices where two skew EV traces of one emitter vertex meet, the triples they
  // give, and the surfaces kept (those triples and the ones found from the edge volumes).
  long eeee_vertices = 0, eeee_tagged_triples = 0, eeee_surfaces = 0, eeee_crossing_wedges = 0;
  // Degenerate E_eEE of coplanar scene edges (eeee_coplanar_wedges): pairs whose plane cuts the
  // emitter, and the fans cast for them.
  long eeee_coplanar_pairs = 0, eeee_coplanar_wedges = 0;
  // Degenerate E_eEE of an emitter edge parallel to a scene edge (eeee_parallel_wedges): the
  // planes (E, e) examined, and the wedges through the edges crossing them.
  long eeee_parallel_planes = 0, eeee_parallel_wedges = 0;
  // Non-emitter EEE (Table 2): edges whose volume was traced (the queue), edges of the polygons
  // met (Queue EEE = candidates / queue), edges examined (EEE k = examined / queue), quadrics
  // formed, culled by the sign test, surfaces kept (EEE Surf.).
  long queue = 0, candidates = 0, examined = 0, quadrics = 0, culled = 0, surfaces = 0;
  // Casting and insertion: visible pieces, arcs inserted, pieces whose conic could not be traced.
  long eeee_segments = 0, eee_segments = 0, arcs = 0, dropped = 0;
  double time_eeee_s = 0, time_eee_identify_s = 0, time_cast_s = 0, time_insert_s = 0;
  EeeCastCounters cast;
};
// into += from, field by field (per-emitter counts summed for the scene).
void accumulate(EeeCounts& into, const EeeCounts& from);

// The volumes between the shadow edges of emitter k and the emitter (§3.3.2: each the convex
// hull of a shadow edge e — a convex or boundary edge in front of the emitter that is a
// silhouette seen from some point of it — and the emitter), traced once through the grid's
// voxels in its box and read by the E_eEE, non-emitter EEE and coplanar-pair searches below:
// per shadow edge, the shadow edges of the polygons met that are not wholly outside the hull
// and do not touch e (the examined edges of Table 2 before the parallel / coplanar filter).
struct EeeEdgeVolumes {
  std::vector<EdgeId> queued;            // the shadow edges, increasing
  std::vector<std::vector<EdgeId>> met;  // per queued edge, increasing
  long candidates = 0;                   // edges of the polygons met, summed (Queue EEE)
};
// `grid` may be null (every polygon is met); the time goes to counts->time_eee_identify_s.
EeeEdgeVolumes trace_edge_volumes(const Scene& scene, const VoxelGrid* grid, EmitterId k, EeeCounts* counts);

// The E_eEE surfaces of emitter k found from the tags of the meshes' vertices (`wedges` are the
// emitter's EV wedges: a tag is an index into them), and, beyond the paper, from the edge volumes
// of the non-emitter EEE search (an emitter edge, a shadow edge and an edge in its volume): a
// triple whose EV lines never meet visibly on a receiver has no tagged vertex. Surface ids from
// `first_surface_id`; `grid` may be null.
// `crossing` (may be null) receives the triples whose scene edges are coplanar and cross.
// `volumes`: emitter k's traced edge volumes (null: traced here), as for the two below.
std::vector<EeeSurface> eeee_surfaces(const Scene& scene, const VoxelGrid* grid, EmitterId k,
                                      const std::vector<Wedge>& wedges, const std::vector<const ReceiverMesh*>& meshes,
                                      int first_surface_id, EeeCounts* counts,
                                      std::vector<std::array<int, 3>>* crossing = nullptr,
                                      const EeeEdgeVolumes* volumes = nullptr);

// The degenerate E_eEE triples (E, e1, e2) whose scene edges are coplanar and cross at a point X
// inside both (overlapping coplanar blockers): the lines meeting all three are those through X
// meeting E, so the surface is the plane (E, X), cast as an emitter-edge x vertex wedge with
// the crossing as its vertex (generator EeEE: the update of Fig. 9(b) applies unchanged).
// `triples` are the candidate (E, e1, e2); surface ids from `first_surface_id`.
std::vector<Wedge> eeee_crossing_wedges(const Scene& scene, EmitterId k, const std::vector<std::array<int, 3>>& triples,
                                        int first_surface_id);

// The degenerate E_eEE surfaces of two coplanar scene edges e1, e2 (parallel, or with crossing
// lines; two edges of different objects in one plane, e.g. the front edges of a desk top and of
// a drawer below it, or of a handle and the desk top): there is no quadric, the lines meeting
// an emitter edge E and both edges are the lines of their plane through the point X where E
// crosses it. Seen from a point P of the plane the two edges project onto one line, so where
// the visible region's boundary runs along that line it passes from one edge to the other as P
// crosses the plane. The lines through a chord's inner points and an edge's end are non-emitter
// EV wedges (events/nonemitter_ev.h); this adds the rays from each end X of the emitter's chord
// that meet both edges, as fans from X through the nearer edge with the farther as far edge
// (Wedge::from_point, generator EeEE {E, e1, e2}). Pairs are found in the edge volumes of the
// non-emitter EEE search; pairs in the plane of a polygon at either edge are left to the face's
// own fans. Surface ids from `first_surface_id`; `grid` may be null.
std::vector<Wedge> eeee_coplanar_wedges(const Scene& scene, const SceneAdjacency& adj, const VoxelGrid* grid,
                                        EmitterId k, int first_surface_id, EeeCounts* counts,
                                        const EeeEdgeVolumes* volumes = nullptr);

// The degenerate E_eEE surfaces of an emitter edge E parallel to a scene edge e and a third
// scene edge x crossing their plane at a point y: the lines meeting all three are the lines of
// the plane through y. Seen from a point of the plane, e projects onto E's line; the emitter EV
// wedges from E's ends through e and from E through e's ends hold the lines through the features'
// ends, and these the lines grazing an occluder of the plane (x a shadow edge crossing it at y),
// where the part of the plane seen through e ends: the wedge from the points of E whose lines
// through y meet e, through y, beyond e (an emitter-edge x vertex wedge with e as far edge,
// generator EeEE {E, e, x}). `wedges` are the emitter's EV wedges (the planes (E, e) are those
// of its vertex x edge wedges that hold an emitter edge). Surface ids from `first_surface_id`.
std::vector<Wedge> eeee_parallel_wedges(const Scene& scene, const VoxelGrid* grid, EmitterId k,
                                        const std::vector<Wedge>& wedges, int first_surface_id, EeeCounts* counts);

// The non-emitter EEE surfaces of emitter k whose valid part cuts the emitter (grid may be null).
std::vector<EeeSurface> nonemitter_eee_surfaces(const Scene& scene, const SceneAdjacency& adj, const VoxelGrid* grid,
                                                EmitterId k, int first_surface_id, EeeCounts* counts,
                                                const EeeEdgeVolumes* volumes = nullptr);

// Casts the surfaces (in parallel) and inserts their visible pieces, in surface order on each
// receiver (the receivers in parallel), into the meshes `receiver(polygon)` returns (null: not a
// receiver of this emitter), as conic arcs; an
// E_eEE piece starting or ending at its emitter vertex joins the vertex tagged by both EV wedges.
void insert_eee_surfaces(const Scene& scene, const EeeCaster& caster, const std::vector<EeeSurface>& surfaces,
                         const std::function<ReceiverMesh*(PolygonId)>& receiver, EeeCounts& counts);

}  // namespace penumbra
