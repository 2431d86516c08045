// Non-emitter EV surfaces (paper §3.2.2, Table 2; NOTES §1, §2): a scene vertex v and a scene
// edge e whose plane cuts the emitter. Seen from a point P on the surface, the projection of v
// passes over the projection of e inside the emitter (three lines a', b', e' concurrent).
//
// The lines of the surface all pass through v, meet e, and reach the emitter polygon; so the
// surface is the family of rays from the chord of the emitter cut by the plane (v, e), through v,
// beyond both v and e. Two orders along a ray occur: e between the emitter and v (the event lies
// beyond v), or v between the emitter and e (the event lies beyond e, and the ray must pass from v
// to e unobstructed). Both are Wedges of the emitter-edge x vertex form — origins on a segment of
// the emitter plane, through v at lambda = 1 — the second with the far edge `far_a..far_b` that
// the visibility step must pass before an event is seen (wedge_cast.cpp).
//
// Identification: per vertex v, the pyramid of v and the emitter, extended through v beyond v
// (Fig. 4), is traced through the voxel grid; the polygons met (the boxes' candidates, refined by
// the pyramid's planes) give the edges examined (Table 2's EV k); a pair is kept when its plane
// cuts the emitter, the lines through v and e reach the emitter polygon, e lies in front of the
// emitter, and the plane supports the object at e and at v (or v is on its object's outline seen
// along the surface, as for emitter-edge x vertex wedges).
#pragma once
#include <memory>
#include <vector>

#include "events/voxel_grid.h"
#include "events/wedge.h"

namespace penumbra {

struct NonEmitterEvCounts {
  long vertices = 0;        // scene vertices in front of the emitter whose pyramid was traced
  long edges_examined = 0;  // edges met in the pyramids, summed (Table 2's EV k = this / vertices)
  long surfaces = 0;        // wedges kept (Table 2's EV Surf.)
  long segments = 0;        // visible pieces they cast (filled by the meshing stage)
};

// The non-emitter EV wedges of emitter k, with surface ids from `first_surface_id` in a fixed
// order (by vertex, then edge). `grid` may be null (every polygon is a candidate).
// `resting` (optional): as for emitter_ev_wedges, the vertices resting on another object's
// edge, whose wedges (v, e) skip the support test at v.
std::vector<Wedge> nonemitter_ev_wedges(const Scene& scene, const SceneAdjacency& adj, const VoxelGrid* grid,
                                        EmitterId k, int first_surface_id, NonEmitterEvCounts* counts,
                                        const std::vector<char>* resting = nullptr);

// The EEE surfaces {e1, e2, x} of two coplanar scene edges e1, e2 and an edge x piercing their
// plane at o (their quadric degenerates into that plane): the fans from the emitter's chord of
// the plane through o whose rays meet both edges, cast beyond the farther one (the window fans of
// a face seen edge-on, for a pair of edges of different objects; eeee_coplanar_wedges gives the
// pairs). Thread-safe: each thread gets its own scratch.
class CoplanarPairFans {
 public:
  CoplanarPairFans(const Scene& scene, const SceneAdjacency& adj, const VoxelGrid* grid, EmitterId k);
  ~CoplanarPairFans();
  // Appends the fans of the pair (e1, e2) in plane n.x = d (unit n) to `out`, surface ids unset.
  void fans(EdgeId e1, EdgeId e2, const Vec3& n, double d, std::vector<Wedge>& out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace penumbra
