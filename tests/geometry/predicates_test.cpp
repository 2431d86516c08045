// The exact predicate kernel against independent exact computations: determinants in exact
// rational arithmetic (CGAL::Exact_rational, not the filtered predicates the kernel falls back
// to), and point-in-polygon against regions whose membership is plain coordinate comparisons.
#include <gtest/gtest.h>

#include <CGAL/Exact_rational.h>

#include <cmath>
#include <random>

#include "geometry/predicates.h"

using namespace penumbra;
using Q = CGAL::Exact_rational;

namespace {

int sign(const Q& q) { return q > 0 ? 1 : (q < 0 ? -1 : 0); }

int exact_orient2d(const Vec2& a, const Vec2& b, const Vec2& c) {
  const Q ax(a.x()), ay(a.y()), bx(b.x()), by(b.y()), cx(c.x()), cy(c.y());
  return sign((bx - ax) * (cy - ay) - (by - ay) * (cx - ax));
}

int exact_orient3d(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  Q u[3], v[3], w[3];
  for (int k = 0; k < 3; ++k) u[k] = Q(b[k]) - Q(a[k]), v[k] = Q(c[k]) - Q(a[k]), w[k] = Q(d[k]) - Q(a[k]);
  return sign(w[0] * (u[1] * v[2] - u[2] * v[1]) + w[1] * (u[2] * v[0] - u[0] * v[2]) +
              w[2] * (u[0] * v[1] - u[1] * v[0]));
}

}  // namespace

TEST(Predicates, Orient2dMatchesExactArithmeticNearDegenerateLines) {
  // Shewchuk's example: points a few ulps around the line y = x, where the rounded determinant
  // has the wrong sign or zero for many of them.
  const Vec2 b(12, 12), c(24, 24);
  const double ulp = std::ldexp(1.0, -53);
  int disagree_naive = 0, n = 0;
  for (int i = 0; i < 64; ++i)
    for (int j = 0; j < 64; ++j) {
      const Vec2 a(0.5 + i * ulp, 0.5 + j * ulp);
      const int want = exact_orient2d(a, b, c);
      EXPECT_EQ(orient2d(a, b, c), want) << i << " " << j;
      const double naive = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
      disagree_naive += (naive > 0 ? 1 : (naive < 0 ? -1 : 0)) != want;
      ++n;
    }
  EXPECT_GT(disagree_naive, 0) << "the test points are not hard enough to need the exact stage";
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int t = 0; t < 2000; ++t) {
    const Vec2 a(U(rng), U(rng)), b(U(rng), U(rng));
    const Vec2 c = a + U(rng) * (b - a);  // on the line, up to the rounding of c
    EXPECT_EQ(orient2d(a, b, c), exact_orient2d(a, b, c));
    const Vec2 d(U(rng), U(rng));
    EXPECT_EQ(orient2d(a, b, d), exact_orient2d(a, b, d));
  }
}

TEST(Predicates, Orient3dMatchesExactArithmetic) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(-1, 1);
  int zero = 0;
  for (int t = 0; t < 3000; ++t) {
    const Vec3 a(U(rng), U(rng), U(rng)), b(U(rng), U(rng), U(rng)), c(U(rng), U(rng), U(rng));
    // Nearly coplanar d (an affine combination, rounded), and a general one.
    const double s = U(rng), r = U(rng);
    const Vec3 d = a + s * (b - a) + r * (c - a);
    const int want = exact_orient3d(a, b, c, d);
    zero += want == 0;
    EXPECT_EQ(orient3d(a, b, c, d), want);
    const Vec3 e(U(rng), U(rng), U(rng));
    EXPECT_EQ(orient3d(a, b, c, e), exact_orient3d(a, b, c, e));
  }
  // Exactly coplanar: integer points of one plane.
  EXPECT_EQ(orient3d(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(5, 7, 0)), 0);
  EXPECT_EQ(orient3d(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)), 1);  // the normal's side
  EXPECT_EQ(orient3d(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, -1)), -1);
  (void)zero;
}

TEST(Predicates, PointInPolygonAgainstAnLShapeOfRectangles) {
  // L = [0,4]x[0,2] union [0,2]x[2,4], both orientations; grid points in quarter steps, many on
  // edges and vertices. Membership from the coordinates alone.
  std::vector<Vec2> L = {{0, 0}, {4, 0}, {4, 2}, {2, 2}, {2, 4}, {0, 4}};
  auto in_rect = [](const Vec2& q, double x0, double x1, double y0, double y1, bool strict) {
    return strict ? (q.x() > x0 && q.x() < x1 && q.y() > y0 && q.y() < y1)
                  : (q.x() >= x0 && q.x() <= x1 && q.y() >= y0 && q.y() <= y1);
  };
  for (int orientation = 0; orientation < 2; ++orientation) {
    for (int i = -4; i <= 20; ++i)
      for (int j = -4; j <= 20; ++j) {
        const Vec2 q(0.25 * i, 0.25 * j);
        const bool closed = in_rect(q, 0, 4, 0, 2, false) || in_rect(q, 0, 2, 2, 4, false);
        const bool open = in_rect(q, 0, 4, 0, 2, true) || in_rect(q, 0, 2, 2, 4, true) ||
                          (q.y() == 2 && q.x() > 0 && q.x() < 2);  // the seam between the rectangles
        const PolygonSide want = open ? PolygonSide::Inside : (closed ? PolygonSide::Boundary : PolygonSide::Outside);
        EXPECT_EQ(point_in_polygon(L, q), want) << q.transpose() << " orientation " << orientation;
      }
    std::reverse(L.begin(), L.end());
  }
}

TEST(Predicates, PointInPolygonOnSlantedEdgesIsExact) {
  // A triangle with slanted edges through points that are exactly representable: (0,0), (3,1),
  // (1,3); points of its edges at thirds are not representable, so test ulp neighbours of a
  // representable edge point against exact orientation of the three edges (convex: inside iff
  // all strictly left).
  const std::vector<Vec2> tri = {{0, 0}, {4, 1}, {1, 4}};
  const Vec2 m(2, 0.5);  // on edge (0,0)-(4,1)
  for (int di = -3; di <= 3; ++di)
    for (int dj = -3; dj <= 3; ++dj) {
      const Vec2 q(std::nextafter(m.x(), di > 0 ? 10.0 : -10.0) * (di != 0) + m.x() * (di == 0),
                   m.y() + dj * std::ldexp(1.0, -54));
      int left = 0, on = 0;
      for (int k = 0; k < 3; ++k) {
        const int o = exact_orient2d(tri[k], tri[(k + 1) % 3], q);
        left += o > 0, on += o == 0;
      }
      const PolygonSide want =
          left == 3 ? PolygonSide::Inside : (left + on == 3 ? PolygonSide::Boundary : PolygonSide::Outside);
      EXPECT_EQ(point_in_polygon(tri, q), want) << di << " " << dj;
    }
}

TEST(Predicates, PointInLoopsWithAHole) {
  const std::vector<std::vector<Vec2>> ring = {{{0, 0}, {4, 0}, {4, 4}, {0, 4}}, {{1, 1}, {1, 3}, {3, 3}, {3, 1}}};
  EXPECT_EQ(point_in_loops(ring, Vec2(0.5, 0.5)), PolygonSide::Inside);
  EXPECT_EQ(point_in_loops(ring, Vec2(2, 2)), PolygonSide::Outside);   // in the hole
  EXPECT_EQ(point_in_loops(ring, Vec2(1, 2)), PolygonSide::Boundary);  // on the hole's edge
  EXPECT_EQ(point_in_loops(ring, Vec2(5, 2)), PolygonSide::Outside);
}

TEST(Predicates, SignedAreaAndCompareYAtX) {
  EXPECT_EQ(signed_area2({{0, 0}, {2, 0}, {2, 1}, {0, 1}}), 4.0);
  EXPECT_EQ(signed_area2({{0, 1}, {2, 1}, {2, 0}, {0, 0}}), -4.0);
  const Vec2 a(0, 0), b(3, 1);  // y = x / 3, not representable at x = 1
  EXPECT_EQ(compare_y_at_x(Vec2(1, 1.0 / 3), a, b), exact_orient2d(a, b, Vec2(1, 1.0 / 3)));
  EXPECT_EQ(compare_y_at_x(Vec2(1.5, 0.5), a, b), 0);
  EXPECT_EQ(compare_y_at_x(Vec2(1.5, 0.5), b, a), 0);  // either direction
  EXPECT_EQ(compare_y_at_x(Vec2(1.5, std::nextafter(0.5, 1.0)), b, a), 1);
  EXPECT_EQ(compare_y_at_x(Vec2(1.5, std::nextafter(0.5, 0.0)), a, b), -1);
}
