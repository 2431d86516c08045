// The exact predicate kernel (every module's topological decisions: the receiver mesh of §3.1,
// point-in-polygon tests of faces, emitters and receivers, triangulation). Each predicate is
// the sign of a polynomial in the double inputs, decided exactly: a floating-point filter
// (Shewchuk's static error bounds) answers when the rounded value is far enough from zero, and
// CGAL's filtered exact kernel (Exact_predicates_inexact_constructions_kernel) decides the rest.
// The filter's bounds assume each operation rounds once: predicates.cpp is compiled with
// -ffp-contract=off (CMakeLists.txt), so no multiply-add is fused.
#pragma once
#include <vector>

#include "geometry/vec.h"

namespace penumbra {

// Sign of the turn a -> b -> c: +1 counter-clockwise (c left of a->b), 0 collinear, -1 clockwise.
int orient2d(const Vec2& a, const Vec2& b, const Vec2& c);

// Side of d relative to the plane through a, b, c: +1 when d is on the side the normal
// (b - a) x (c - a) points to, 0 coplanar, -1 on the other side.
int orient3d(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);

// Where q lies relative to a closed polygon (any orientation, simple or not; for a non-simple
// one, inside means an odd crossing number): exactly, with the boundary an answer of its own.
enum class PolygonSide { Outside = -1, Boundary = 0, Inside = 1 };
PolygonSide point_in_polygon(const std::vector<Vec2>& polygon, const Vec2& q);

// The same for a region bounded by several loops (outer boundaries and holes, even-odd rule):
// Boundary when q is on any loop.
PolygonSide point_in_loops(const std::vector<std::vector<Vec2>>& loops, const Vec2& q);

// Twice the signed area (shoelace, in double): > 0 for a counter-clockwise polygon. A value,
// not a predicate: where its sign must be exact, use orient2d on a triangle.
double signed_area2(const std::vector<Vec2>& polygon);

// The sign of p.y - y(p.x) for the line through a and b with a.x != b.x (CGAL's
// Compare_y_at_x_2 for a non-vertical segment): +1 above, 0 on, -1 below. Exact.
int compare_y_at_x(const Vec2& p, const Vec2& a, const Vec2& b);

// Lexicographic (x, then y) comparison: -1, 0, +1.
inline int compare_xy(const Vec2& a, const Vec2& b) {
  if (a.x() < b.x()) return -1;
  if (a.x() > b.x()) return 1;
  if (a.y() < b.y()) return -1;
  if (a.y() > b.y()) return 1;
  return 0;
}

// Half of the circle of directions a vector d = q - p falls in, exactly: 0 for angles in
// [0, pi), 1 for [pi, 2pi). Used to order directions around a vertex counter-clockwise from +x.
inline int direction_half(const Vec2& p, const Vec2& q) {
  if (q.y() > p.y()) return 0;
  if (q.y() < p.y()) return 1;
  return q.x() > p.x() ? 0 : 1;
}

inline double cross2(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

}  // namespace penumbra
