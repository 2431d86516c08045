// D0 discontinuities (paper §3; [Heck92a]): where objects touch, radiance is discontinuous
// along the contact lines. An edge of one object lying in the plane of a polygon of another
// (face-to-face contact: the outline of the touching face; edge contact: a leaning part) is
// clipped to that polygon and inserted on it. Neighbours come from the voxel grid.
#pragma once
#include <vector>

#include "events/voxel_grid.h"
#include "scene/adjacency.h"
#include "scene/scene.h"

namespace penumbra {

// Distance, relative to the scene size, within which an edge counts as lying on a polygon's
// plane (D0) and a vertex on another object's edge (a T-contact): the meshing's and the
// incremental backprojection's one contact tolerance.
constexpr double kContactTolerance = 1e-7;

struct ContactSegment {
  PolygonId receiver = -1;
  EdgeId edge = -1;  // the touching edge (of another object)
  Vec3 a, b;
};

// Contact segments, deterministic order (by edge, then receiver). `tol` is the distance within
// which an edge counts as lying on a plane (absolute; callers use a fraction of the scene size).
std::vector<ContactSegment> d0_contacts(const Scene& scene, const VoxelGrid& grid, double tol);

// The parts of segment [a, b] (in the polygon's plane) inside polygon p, as parameter
// intervals of [0, 1]; exposed for tests.
std::vector<std::pair<double, double>> clip_segment_to_polygon(const Scene& scene, const Polygon& p, const Vec3& a,
                                                               const Vec3& b);

// Beyond the paper (which assumes no interpenetration): for each pair of objects that
// interpenetrate, the segments where a polygon of one passes through a polygon of the other, as
// contact lines on both (edge id -2 - q for the segment on p where polygon q passes through it).
// Shadows stay exact on both sides of the line where a blocker enters a receiver.
std::vector<ContactSegment> interpenetration_contacts(const Scene& scene,
                                                      const std::vector<std::pair<ObjectId, ObjectId>>& pairs,
                                                      double tol);

// Vertices where a corner of one object rests on an edge of another, inside it (a T-contact: a
// chair base's arm ending on its neighbour's side), flagged 1. The two objects' outline seen from
// a point has a corner there that neither object has alone, so v's EV wedges are events though
// the support tests at v (NOTES §1, on v's own object) reject them. `tol` absolute.
std::vector<char> vertices_resting_on_edges(const Scene& scene, const SceneAdjacency& adj, const VoxelGrid& grid,
                                            double tol);
// The same contacts with the edges: per vertex, the edges of other objects whose interior holds
// it (the incremental backprojection's corner at v', backprojection/incremental.cpp).
std::vector<std::vector<EdgeId>> edges_under_vertices(const Scene& scene, const SceneAdjacency& adj,
                                                      const VoxelGrid& grid, double tol);

// The trace of the plane n.x = d on polygon p: the parts of the line where the two planes meet
// that lie inside p (its outline included). Empty when the plane does not cut p by more than
// `tol` on both sides (absolute), or is parallel to it.
std::vector<std::pair<Vec3, Vec3>> plane_trace_on_polygon(const Scene& scene, PolygonId p, const Vec3& n, double d,
                                                          double tol);

}  // namespace penumbra
