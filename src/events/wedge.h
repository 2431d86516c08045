// EV discontinuity surfaces as wedges (paper §3, §3.2.1; NOTES §1). A wedge is the part of the
// plane through a vertex and an edge swept by the rays from the generator through the blocker
// feature, beyond the feature:
//   - emitter vertex s × scene edge e   (EmitterVertexEdge): rays from s through the points of e;
//   - emitter edge E × scene vertex v   (EmitterEdgeVertex): rays from the points of E through v;
//   - scene vertex × scene edge (NonEmitterEV, events/nonemitter_ev.h), cast the same way.
// Both are described uniformly as a one-parameter family of rays R(t), t in [0, 1]: origin O(t),
// through the blocker feature point F(t) (ray parameter lambda = 1 there). A wedge is a real
// visual event where its plane *supports* the blocker at the feature (all of the object's faces
// at the feature on one side, locally — NOTES §1), or, for an emitter edge x vertex wedge, where
// the vertex is on the object's outline seen from the emitter edge even though the plane cuts
// the object there (NOTES §1 misses this case); and the feature must lie in front of the emitter
// (an emitter emits on its front side only).
#pragma once
#include <vector>

#include "geometry/vec.h"
#include "mesh/generator.h"
#include "scene/adjacency.h"
#include "scene/scene.h"

namespace penumbra {

struct Wedge {
  Generator generator;  // type, emitter, feature ids, surface id (its index), maximal flag
  // The generator feature: a point (gen_a == gen_b) for vertex generators, a segment for edges.
  Vec3 gen_a, gen_b;
  // The blocker feature: a segment for edge blockers, a point (blk_a == blk_b) for vertices.
  Vec3 blk_a, blk_b;
  Vec3 normal;  // unit normal of the wedge plane
  double offset = 0;
  // Side of the plane the emitter lies on (+1 / -1), 0 when the plane cuts it; the lit side of a
  // maximal wedge.
  int emitter_side = 0;
  // Non-emitter EV wedges (events/nonemitter_ev.h) take the emitter-edge x vertex form: origins
  // on the emitter's chord, through the scene vertex; where the vertex lies between the emitter
  // and the edge, the event starts beyond that far edge.
  bool far_edge = false;
  Vec3 far_a = Vec3::Zero(), far_b = Vec3::Zero();
  // The rays come from one point gen_a through the blocker segment (emitter vertex x edge; a
  // face-plane wedge from one end of the chord, events/nonemitter_ev.h).
  bool from_point = false;
  bool point_generator() const { return generator.type == SurfaceType::EmitterVertexEdge || from_point; }

  // The ray family: origin O(t) and feature point F(t) of ray t in [0, 1].
  Vec3 origin(double t) const { return point_generator() ? gen_a : Vec3(gen_a + t * (gen_b - gen_a)); }
  Vec3 feature(double t) const { return point_generator() ? Vec3(blk_a + t * (blk_b - blk_a)) : blk_a; }
  // Ray parameter t of a point x of the wedge plane: the ray of the family through x, found by
  // central projection through the generator point (or through the blocker vertex) onto the
  // other feature's line. Returns NaN where undefined (x on the projection centre's parallel).
  double ray_of(const Vec3& x) const;
  // Position of x along ray t: 0 at O(t), 1 at F(t).
  double lambda(double t, const Vec3& x) const;
};

// Does the plane (n, offset) support the object at edge e, i.e. do the faces at e lie locally on
// one side (faces in the plane allowed)? Open-surface boundary edges always do.
bool plane_supports_edge(const Scene& scene, EdgeId e, const Vec3& n, double offset, double tol);
// ... at vertex v: every incident edge on one side, and no incident polygon with a reflex corner
// at v (its sector would straddle any plane but its own).
bool plane_supports_vertex(const Scene& scene, const SceneAdjacency& adj, VertexId v, const Vec3& n, double offset,
                           double tol);

// Is v on the outline of its object seen from x: a boundary edge at v, or an edge at v whose two
// polygons face x oppositely.
bool silhouette_vertex_from(const Scene& scene, const SceneAdjacency& adj, VertexId v, const Vec3& x);

struct WedgeCounts {
  long candidates = 0;           // (feature, feature) pairs examined
  long emitter_vertex_edge = 0;  // real events kept, by type
  long emitter_edge_vertex = 0;
  long maximal = 0;
};

// All emitter EV wedges of an emitter that are real visual events (support test at the blocker
// feature, feature in front of the emitter). `maximal` marks the wedges whose plane separates the
// emitter from the blocker (the light/penumbra boundary of [CaFu91], §3.2.1). Surface ids are
// assigned in a deterministic order starting at `first_surface_id`.
// `resting` (optional, per vertex): the vertices resting on another object's edge
// (vertices_resting_on_edges), whose emitter-edge x vertex wedges are kept whatever the support
// test at v says.
std::vector<Wedge> emitter_ev_wedges(const Scene& scene, const SceneAdjacency& adj, EmitterId emitter,
                                     int first_surface_id, WedgeCounts* counts,
                                     const std::vector<char>* resting = nullptr);

}  // namespace penumbra
