// Planar-polygon utilities in double precision: Newell normal and area, clipping to a half-space
// (Sutherland–Hodgman on one plane, used for the horizon clipping of Eq. 1), a 2-D frame of a
// plane, and ear-clipping triangulation of simple (possibly non-convex) polygons, used to hand
// scene polygons to Embree (accel/) while keeping triangle -> polygon ids.
#pragma once
#include <array>
#include <vector>

#include "geometry/vec.h"

namespace penumbra {

// Newell's vector: its direction is the normal of the polygon by the right-hand rule on the
// vertex order, its length twice the (vector) area. Exact zero for fewer than 3 vertices.
Vec3 newell_vector(const std::vector<Vec3>& poly);
inline double polygon_area(const std::vector<Vec3>& poly) { return 0.5 * newell_vector(poly).norm(); }

// Sutherland–Hodgman clipping against one plane: keeps the part with n.x >= offset. Vertices on
// the plane are kept, a crossing edge gets one new vertex; orientation is preserved. The result
// may have fewer than 3 vertices (nothing left) or collinear runs along the plane (harmless for
// Eq. 1: edges on the plane contribute nothing once the plane is the horizon).
std::vector<Vec3> clip_polygon_to_halfspace(const std::vector<Vec3>& poly, const Vec3& n, double offset);

// The 2-D frame of a plane with normal `n` obtained by dropping its dominant coordinate: the
// coordinates kept are (u, v) = (x[i], x[j]) with (i, j) chosen so that counter-clockwise in
// (u, v) is counter-clockwise about n. The map is an affine bijection of the plane onto R^2 and is
// exact on the coordinates (no rounding), which the exact backprojection relies on.
struct DropAxisFrame {
  int drop = 2, i = 0, j = 1;
  explicit DropAxisFrame(const Vec3& n);
  Vec2 to2(const Vec3& p) const { return Vec2(p[i], p[j]); }
};

// Ear-clipping triangulation of a simple polygon (convex or not, collinear vertices allowed),
// given with its normal. Returns index triples into `poly`, each counter-clockwise about
// `normal`; at most n - 2 triangles for n vertices (zero-area ears, e.g. at collinear vertices,
// are dropped). For a non-simple input it still terminates and returns a fan of what is left.
std::vector<std::array<int, 3>> triangulate_polygon(const std::vector<Vec3>& poly, const Vec3& normal);

// The same for a region with holes: pts holds the outer loop, then each hole loop from
// hole_begin[h] on (holes clockwise, as Emitter stores them). Each hole is joined to the outer
// boundary by a bridge (the shortest segment from a hole vertex that crosses no boundary), and
// the resulting weakly simple loop is ear-clipped. Index triples into pts.
std::vector<std::array<int, 3>> triangulate_polygon_with_holes(const std::vector<Vec3>& pts,
                                                               const std::vector<int>& hole_begin, const Vec3& normal);

}  // namespace penumbra
