// Eq. 1 (geometry/irradiance.h) against closed-form configuration factors from the literature,
// horizon clipping, non-convex polygons, holes and degenerate input.
//
// Closed forms (Siegel & Howell, "Thermal Radiation Heat Transfer"; J. R. Howell, "A Catalog of
// Radiation Heat Transfer Configuration Factors", thermalradiation.net, section B, differential
// element to finite area):
//  * element parallel to a rectangle a x b at distance c, on the normal through one corner:
//      A = a/c, B = b/c,
//      F = 1/(2 pi) [ A/sqrt(1+A^2) atan(B/sqrt(1+A^2)) + B/sqrt(1+B^2) atan(A/sqrt(1+B^2)) ].
//  * element in a plane at 90 degrees to a rectangle (the Phi = 90 degree case of catalogue entry
//    B-8), on the normal to the line of intersection through one corner of the rectangle; the
//    rectangle has width b along that line and height a, the element is at distance c:
//      X = a/b, Y = c/b,
//      F = 1/(2 pi) [ atan(1/Y) - Y/sqrt(X^2+Y^2) atan(1/sqrt(X^2+Y^2)) ].
// Both were also checked by midpoint quadrature (600^2 cells) to 1e-7 before being written here.
// Our factor is pi * F (irradiance = radiance * factor).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "geometry/irradiance.h"
#include "geometry/polygon.h"

namespace penumbra {
namespace {

double parallel_corner_F(double a, double b, double c) {
  const double A = a / c, B = b / c;
  const double sA = std::sqrt(1 + A * A), sB = std::sqrt(1 + B * B);
  return (A / sA * std::atan(B / sA) + B / sB * std::atan(A / sB)) / (2 * M_PI);
}

double perpendicular_F(double height, double width, double c) {
  const double X = height / width, Y = c / width;
  const double r = std::sqrt(X * X + Y * Y);
  return (std::atan(1 / Y) - Y / r * std::atan(1 / r)) / (2 * M_PI);
}

// Rectangle z = c, [x0,x1] x [y0,y1], facing down (normal -z, CCW about -z).
std::vector<Vec3> ceiling_rect(double x0, double x1, double y0, double y1, double c) {
  return {{x0, y0, c}, {x0, y1, c}, {x1, y1, c}, {x1, y0, c}};
}
// Rectangle y = c, [x0,x1] x [z0,z1], facing -y.
std::vector<Vec3> wall_rect(double x0, double x1, double z0, double z1, double c) {
  return {{x0, c, z0}, {x1, c, z0}, {x1, c, z1}, {x0, c, z1}};
}

void expect_rel(double got, double want, double rel) {
  EXPECT_LE(std::abs(got - want), rel * std::abs(want)) << "got " << got << " want " << want;
}

TEST(Irradiance, ParallelRectangleCornerClosedForm) {
  const Vec3 P(0, 0, 0), n(0, 0, 1);
  for (double a : {0.1, 1.0, 2.5, 10.0})
    for (double b : {0.3, 1.0, 7.0})
      for (double c : {0.05, 1.0, 4.0}) {
        const double f = polygon_irradiance_factor(ceiling_rect(0, a, 0, b, c), P, n);
        expect_rel(f, M_PI * parallel_corner_F(a, b, c), 1e-9);
      }
}

TEST(Irradiance, ParallelRectangleTranslatedPoint) {
  // Same configuration away from the origin and with the corner elsewhere: pure translation.
  const Vec3 T(12.5, -3.25, 7.0);
  const auto r = ceiling_rect(0, 1.5, 0, 0.75, 2.0);
  std::vector<Vec3> moved;
  for (const Vec3& v : r) moved.push_back(v + T);
  expect_rel(polygon_irradiance_factor(moved, T, Vec3::UnitZ()), M_PI * parallel_corner_F(1.5, 0.75, 2.0), 1e-9);
}

TEST(Irradiance, PerpendicularRectangleClosedForm) {
  const Vec3 P(0, 0, 0), n(0, 0, 1);
  for (double width : {0.2, 1.0, 3.0})
    for (double height : {0.5, 1.0, 5.0})
      for (double c : {0.1, 1.0, 2.0}) {
        const double f = polygon_irradiance_factor(wall_rect(0, width, 0, height, c), P, n);
        expect_rel(f, M_PI * perpendicular_F(height, width, c), 1e-9);
      }
}

TEST(Irradiance, FullHemisphereLimit) {
  // A huge ceiling: F -> 1, factor -> pi.
  EXPECT_NEAR(polygon_irradiance_factor(ceiling_rect(-1e6, 1e6, -1e6, 1e6, 1), Vec3::Zero(), Vec3::UnitZ()), M_PI,
              1e-5);
}

TEST(Irradiance, HorizonClippingHalfBelowTangentPlane) {
  // A wall light spanning z in [-h1, h2]: only z >= 0 is above P's tangent plane; the result
  // must equal the closed form for the part [0, h2].
  const Vec3 P(0, 0, 0), n(0, 0, 1);
  for (double h1 : {0.5, 2.0})
    for (double h2 : {0.3, 1.7}) {
      const double f = polygon_irradiance_factor(wall_rect(0, 1.2, -h1, h2, 0.8), P, n);
      expect_rel(f, M_PI * perpendicular_F(h2, 1.2, 0.8), 1e-9);
      // Unclipped would be wrong (the lower half contributes with the wrong sign of cos).
      EXPECT_GT(std::abs(polygon_irradiance_factor_unclipped(wall_rect(0, 1.2, -h1, h2, 0.8), P, n) - f), 1e-3);
    }
  // Entirely below the horizon: nothing.
  EXPECT_EQ(polygon_irradiance_factor(wall_rect(0, 1, -2, -1, 1), P, n), 0.0);
}

TEST(Irradiance, HorizonClippingTiltedReceiverVsQuadrature) {
  // Tilted receiver normal; compare with midpoint quadrature of max(cos,0) cos'/r^2.
  const auto poly = ceiling_rect(-1, 2, -0.5, 1.5, 1.0);
  const Vec3 P(0.2, 0.1, 0.0);
  const Vec3 n = Vec3(1.0, 0.3, 0.4).normalized();
  const int N = 1500;
  double q = 0;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) {
      const Vec3 x(-1 + 3.0 * (i + 0.5) / N, -0.5 + 2.0 * (j + 0.5) / N, 1.0);
      const Vec3 d = x - P;
      const double r2 = d.squaredNorm(), r = std::sqrt(r2);
      const double c1 = std::max(0.0, n.dot(d) / r), c2 = d.z() / r;
      q += c1 * c2 / r2;
    }
  q *= (3.0 / N) * (2.0 / N);
  EXPECT_NEAR(polygon_irradiance_factor(poly, P, n), q, 2e-5);
}

TEST(Irradiance, NonConvexLShapeIsSumOfRectangles) {
  const Vec3 P(0.3, -0.2, 0), n = Vec3(0.1, 0.2, 1).normalized();
  // L: [0,2]x[0,1] u [0,1]x[1,2] at z = 1.5, facing down (CCW about -z).
  const std::vector<Vec3> L = {{0, 0, 1.5}, {0, 2, 1.5}, {1, 2, 1.5}, {1, 1, 1.5}, {2, 1, 1.5}, {2, 0, 1.5}};
  const double sum = polygon_irradiance_factor(ceiling_rect(0, 2, 0, 1, 1.5), P, n) +
                     polygon_irradiance_factor(ceiling_rect(0, 1, 1, 2, 1.5), P, n);
  expect_rel(polygon_irradiance_factor(L, P, n), sum, 1e-12);
  // Also under partial horizon clipping (a strongly tilted receiver).
  const Vec3 m = Vec3(1, 0.2, 0.3).normalized();
  const double sum2 = polygon_irradiance_factor(ceiling_rect(0, 2, 0, 1, 1.5), P, m) +
                      polygon_irradiance_factor(ceiling_rect(0, 1, 1, 2, 1.5), P, m);
  expect_rel(polygon_irradiance_factor(L, P, m), sum2, 1e-12);
}

TEST(Irradiance, HoleIsOuterMinusHole) {
  const Vec3 P(0.4, 0.7, 0), n(0, 0, 1);
  const auto outer = ceiling_rect(0, 3, 0, 3, 2);
  const auto hole_ccw = ceiling_rect(1, 2, 1, 2, 2);
  std::vector<Vec3> hole_cw(hole_ccw.rbegin(), hole_ccw.rend());
  const double want = polygon_irradiance_factor(outer, P, n) - polygon_irradiance_factor(hole_ccw, P, n);
  // Independent: the frame as four rectangles.
  const double frame = polygon_irradiance_factor(ceiling_rect(0, 3, 0, 1, 2), P, n) +
                       polygon_irradiance_factor(ceiling_rect(0, 3, 2, 3, 2), P, n) +
                       polygon_irradiance_factor(ceiling_rect(0, 1, 1, 2, 2), P, n) +
                       polygon_irradiance_factor(ceiling_rect(2, 3, 1, 2, 2), P, n);
  expect_rel(want, frame, 1e-12);
  expect_rel(polygon_irradiance_factor(PolygonWithHoles{outer, {hole_ccw}}, P, n), frame, 1e-12);
  expect_rel(polygon_irradiance_factor(PolygonWithHoles{outer, {hole_cw}}, P, n), frame, 1e-12);
}

TEST(Irradiance, OrientationSign) {
  const auto r = ceiling_rect(0, 1, 0, 1, 1);
  std::vector<Vec3> rev(r.rbegin(), r.rend());
  const double f = polygon_irradiance_factor(r, Vec3(0.2, 0.2, 0), Vec3::UnitZ());
  EXPECT_GT(f, 0);
  EXPECT_DOUBLE_EQ(polygon_irradiance_factor(rev, Vec3(0.2, 0.2, 0), Vec3::UnitZ()), -f);
}

TEST(Irradiance, NoNaNOnEmitterPlaneAndDegenerateEdges) {
  const auto r = ceiling_rect(0, 1, 0, 1, 1);
  const Vec3 n = -Vec3::UnitZ();  // looking along the plane would be n = x; try several
  for (const Vec3& N : {Vec3(0, 0, 1), Vec3(0, 0, -1), Vec3(1, 0, 0), Vec3(0.6, 0.8, 0)})
    for (const Vec3& P : {Vec3(0.5, 0.5, 1), Vec3(2, 2, 1), Vec3(0, 0, 1), Vec3(0.5, 0, 1), Vec3(1, 1, 1),
                          Vec3(0.5, 0.5, 1 + 1e-300), Vec3(-3, 0.5, 1)}) {
      const double f = polygon_irradiance_factor(r, P, N);
      EXPECT_TRUE(std::isfinite(f));
      EXPECT_EQ(f, 0.0) << P.transpose();
    }
  (void)n;
  // Degenerate edges: repeated vertices, collinear vertices, P on a vertex, P on an edge.
  std::vector<Vec3> dup = {{0, 0, 1}, {0, 0, 1}, {0, 1, 1}, {0.5, 1, 1}, {1, 1, 1}, {1, 1, 1}, {1, 0, 1}};
  const double f0 = polygon_irradiance_factor(r, Vec3(0.3, 0.3, 0), Vec3::UnitZ());
  expect_rel(polygon_irradiance_factor(dup, Vec3(0.3, 0.3, 0), Vec3::UnitZ()), f0, 1e-13);
  // A wall light with P on its bottom edge line (P collinear with an edge), and on its corner.
  for (const Vec3& P : {Vec3(0.5, 1, 0), Vec3(0, 1, 0), Vec3(-1, 1, 0)}) {
    const double f = polygon_irradiance_factor(wall_rect(0, 1, 0, 1, 1), P, Vec3::UnitZ());
    EXPECT_TRUE(std::isfinite(f));
    EXPECT_EQ(f, 0.0);  // P is on the wall's plane y = 1
  }
  // Below P's horizon only a segment touches the plane: zero, finite.
  EXPECT_EQ(polygon_irradiance_factor(wall_rect(0, 1, -1, 0, 1), Vec3::Zero(), Vec3::UnitZ()), 0.0);
  // Fewer than three vertices, zero-area polygons.
  EXPECT_EQ(polygon_irradiance_factor(std::vector<Vec3>{{0, 0, 1}, {1, 0, 1}}, Vec3::Zero(), Vec3::UnitZ()), 0.0);
  EXPECT_EQ(polygon_irradiance_factor(std::vector<Vec3>{{0, 0, 1}, {1, 0, 1}, {2, 0, 1}}, Vec3::Zero(), Vec3::UnitZ()),
            0.0);
  // Inf / NaN point: never crash; result may be NaN only for NaN input.
  EXPECT_NO_THROW(polygon_irradiance_factor(r, Vec3(NAN, 0, 0), Vec3::UnitZ()));
}

TEST(Irradiance, EmitterFrontSideOnly) {
  const std::vector<Vec3> e = ceiling_rect(0, 1, 0, 1, 2);  // emits downwards: plane -z . x = -2
  const Vec3 normal = -Vec3::UnitZ();
  const double f = M_PI * parallel_corner_F(1, 1, 2);
  EXPECT_NEAR(emitter_irradiance_factor(e, normal, -2, Vec3::Zero(), Vec3::UnitZ()), f, 1e-12);
  EXPECT_EQ(emitter_irradiance_factor(e, normal, -2, Vec3(0, 0, 3), -Vec3::UnitZ()), 0.0);      // behind
  EXPECT_EQ(emitter_irradiance_factor(e, normal, -2, Vec3(0.5, 0.5, 2), -Vec3::UnitZ()), 0.0);  // on plane
}

// ---- triangulation (used by accel/) ----

bool point_in_polygon_2d(const std::vector<Vec3>& poly, double x, double y) {  // even-odd, z ignored
  bool in = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Vec3 &a = poly[i], &b = poly[j];
    if ((a.y() > y) != (b.y() > y) && x < (b.x() - a.x()) * (y - a.y()) / (b.y() - a.y()) + a.x()) in = !in;
  }
  return in;
}

// How many of the triangles (z ignored, counter-clockwise about sign * z) hold (x, y) strictly.
int triangles_containing(const std::vector<Vec3>& pts, const std::vector<std::array<int, 3>>& tris, double sign,
                         double x, double y) {
  auto o = [](const Vec3& p, const Vec3& q, double X, double Y) {
    return (q.x() - p.x()) * (Y - p.y()) - (q.y() - p.y()) * (X - p.x());
  };
  int count = 0;
  for (const auto& t : tris) {
    const Vec3 &a = pts[t[0]], &b = pts[t[1]], &c = pts[t[2]];
    if (sign * o(a, b, x, y) > 0 && sign * o(b, c, x, y) > 0 && sign * o(c, a, x, y) > 0) ++count;
  }
  return count;
}

TEST(Triangulation, NonConvexCoversPolygonExactly) {
  // A comb with collinear vertices, given CW and CCW about +z.
  std::vector<Vec3> comb = {{0, 0, 0}, {5, 0, 0}, {5, 3, 0}, {4, 3, 0}, {4, 1, 0}, {3, 1, 0},  {3, 3, 0},
                            {2, 3, 0}, {2, 1, 0}, {1, 1, 0}, {1, 3, 0}, {0, 3, 0}, {0, 1.5, 0}};
  for (int flip = 0; flip < 2; ++flip) {
    std::vector<Vec3> poly = comb;
    if (flip) std::reverse(poly.begin(), poly.end());
    const Vec3 normal = newell_vector(poly).normalized();
    const auto tris = triangulate_polygon(poly, normal);
    double area = 0;
    for (const auto& t : tris) {
      const Vec3 c = (poly[t[1]] - poly[t[0]]).cross(poly[t[2]] - poly[t[0]]);
      EXPECT_GT(c.dot(normal), 0);  // CCW about the normal
      area += 0.5 * c.norm();
    }
    EXPECT_NEAR(area, polygon_area(poly), 1e-12);
    EXPECT_NEAR(area, 5 * 3 - 2 * 2, 1e-12);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> U(-0.5, 5.5);
    for (int s = 0; s < 2000; ++s) {
      const double x = U(rng), y = U(rng) * 0.7;
      const int count = triangles_containing(poly, tris, normal.z() > 0 ? 1 : -1, x, y);
      EXPECT_EQ(count, point_in_polygon_2d(poly, x, y) ? 1 : 0) << x << "," << y;
    }
  }
}

// A square with two holes (one an L, one a triangle, clockwise as Emitter stores them): the
// triangles are counter-clockwise, cover outer minus holes exactly (area, and every random point
// of the region in exactly one triangle, points of the holes and outside in none).
TEST(Triangulation, WithHolesCoversTheRegionExactly) {
  const std::vector<Vec3> outer = {{0, 0, 0}, {6, 0, 0}, {6, 4, 0}, {0, 4, 0}};
  std::vector<Vec3> ell = {{1, 1, 0}, {3, 1, 0}, {3, 2, 0}, {2, 2, 0}, {2, 3, 0}, {1, 3, 0}};
  std::vector<Vec3> tri = {{4, 1, 0}, {5, 1, 0}, {4.5, 3, 0}};
  std::reverse(ell.begin(), ell.end());
  std::reverse(tri.begin(), tri.end());
  std::vector<Vec3> pts = outer;
  const std::vector<int> holes = {int(pts.size()), int(pts.size() + ell.size())};
  pts.insert(pts.end(), ell.begin(), ell.end());
  pts.insert(pts.end(), tri.begin(), tri.end());
  const Vec3 normal = Vec3::UnitZ();
  const auto tris = triangulate_polygon_with_holes(pts, holes, normal);
  double area = 0;
  for (const auto& t : tris) {
    const Vec3 c = (pts[t[1]] - pts[t[0]]).cross(pts[t[2]] - pts[t[0]]);
    EXPECT_GT(c.dot(normal), 0);
    area += 0.5 * c.norm();
  }
  EXPECT_NEAR(area, 24 - 3 - 1, 1e-12);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-0.5, 6.5);
  for (int s = 0; s < 3000; ++s) {
    const double x = U(rng), y = U(rng) * 0.7;
    const int count = triangles_containing(pts, tris, 1, x, y);
    const bool in =
        point_in_polygon_2d(outer, x, y) && !point_in_polygon_2d(ell, x, y) && !point_in_polygon_2d(tri, x, y);
    EXPECT_EQ(count, in ? 1 : 0) << x << "," << y;
  }
}

}  // namespace
}  // namespace penumbra
