// The exact predicate kernel (see predicates.h). Compiled with -ffp-contract=off.
#include "geometry/predicates.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace penumbra {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
constexpr double kEps = std::numeric_limits<double>::epsilon() * 0.5;  // unit roundoff

int sign_of(CGAL::Orientation o) { return o == CGAL::POSITIVE ? 1 : (o == CGAL::NEGATIVE ? -1 : 0); }

}  // namespace

int orient2d(const Vec2& a, const Vec2& b, const Vec2& c) {
  // Static filter first (Shewchuk's orient2d stage A bound): when |det| exceeds the bound on
  // its rounding error, its sign is exact; otherwise CGAL decides exactly.
  const double detleft = (a.x() - c.x()) * (b.y() - c.y());
  const double detright = (a.y() - c.y()) * (b.x() - c.x());
  const double det = detleft - detright;
  const double bound = (3.0 + 16.0 * kEps) * kEps * (std::abs(detleft) + std::abs(detright));
  if (det > bound) return 1;
  if (-det > bound) return -1;
  return sign_of(CGAL::orientation(K::Point_2(a.x(), a.y()), K::Point_2(b.x(), b.y()), K::Point_2(c.x(), c.y())));
}

int orient3d(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  // Shewchuk's orient3d stage A bound on det = (a - d) . ((b - d) x (c - d)), whose sign is
  // that of (d - a) . ((b - a) x (c - a)) with the opposite sign.
  const double adx = a.x() - d.x(), bdx = b.x() - d.x(), cdx = c.x() - d.x();
  const double ady = a.y() - d.y(), bdy = b.y() - d.y(), cdy = c.y() - d.y();
  const double adz = a.z() - d.z(), bdz = b.z() - d.z(), cdz = c.z() - d.z();
  const double bdxcdy = bdx * cdy, cdxbdy = cdx * bdy;
  const double cdxady = cdx * ady, adxcdy = adx * cdy;
  const double adxbdy = adx * bdy, bdxady = bdx * ady;
  const double det = adz * (bdxcdy - cdxbdy) + bdz * (cdxady - adxcdy) + cdz * (adxbdy - bdxady);
  const double permanent = (std::abs(bdxcdy) + std::abs(cdxbdy)) * std::abs(adz) +
                           (std::abs(cdxady) + std::abs(adxcdy)) * std::abs(bdz) +
                           (std::abs(adxbdy) + std::abs(bdxady)) * std::abs(cdz);
  const double bound = (7.0 + 56.0 * kEps) * kEps * permanent;
  if (det > bound) return -1;
  if (-det > bound) return 1;
  // CGAL: POSITIVE when d is on the positive side of the plane (a, b, c), i.e. (a, b, c, d) is
  // a positively oriented tetrahedron: d on the side (b - a) x (c - a) points to.
  return sign_of(CGAL::orientation(K::Point_3(a.x(), a.y(), a.z()), K::Point_3(b.x(), b.y(), b.z()),
                                   K::Point_3(c.x(), c.y(), c.z()), K::Point_3(d.x(), d.y(), d.z())));
}

PolygonSide point_in_polygon(const std::vector<Vec2>& poly, const Vec2& q) {
  // Crossing number along the ray from q towards +x, half-open in y (an edge counts when one
  // end is above q and the other on or below), with each crossing decided by orient2d: an
  // upward edge passes right of q when q is left of it.
  bool in = false;
  const size_t n = poly.size();
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vec2 &a = poly[j], &b = poly[i];
    const bool a_above = a.y() > q.y(), b_above = b.y() > q.y();
    if (a_above == b_above) {
      // Not crossing the ray's line, but q may lie on the edge (horizontal, or ending at q.y).
      if (a.y() == q.y() || b.y() == q.y()) {
        if (std::min(a.x(), b.x()) <= q.x() && q.x() <= std::max(a.x(), b.x()) && std::min(a.y(), b.y()) <= q.y() &&
            q.y() <= std::max(a.y(), b.y()) && orient2d(a, b, q) == 0)
          return PolygonSide::Boundary;
      }
      continue;
    }
    const int o = orient2d(a, b, q);
    if (o == 0) return PolygonSide::Boundary;  // q strictly between the ends in y, on the line
    if ((o > 0) == b_above) in = !in;          // upward edge with q on its left, or downward with q on its right
  }
  return in ? PolygonSide::Inside : PolygonSide::Outside;
}

PolygonSide point_in_loops(const std::vector<std::vector<Vec2>>& loops, const Vec2& q) {
  bool in = false;
  for (const std::vector<Vec2>& l : loops) {
    const PolygonSide s = point_in_polygon(l, q);
    if (s == PolygonSide::Boundary) return s;
    in ^= s == PolygonSide::Inside;
  }
  return in ? PolygonSide::Inside : PolygonSide::Outside;
}

double signed_area2(const std::vector<Vec2>& poly) {
  double s = 0;
  const size_t n = poly.size();
  for (size_t i = 0, j = n - 1; i < n; j = i++) s += poly[j].x() * poly[i].y() - poly[i].x() * poly[j].y();
  return s;
}

int compare_y_at_x(const Vec2& p, const Vec2& a, const Vec2& b) {
  // Above the line <=> left of it when walking towards +x.
  return a.x() < b.x() ? orient2d(a, b, p) : orient2d(b, a, p);
}

}  // namespace penumbra
