#include "geometry/irradiance.h"

#include <algorithm>
#include <cmath>

#include "geometry/polygon.h"

namespace penumbra {

namespace {

// Largest distance of a vertex from the first one: the polygon's size for relative tolerances.
double polygon_size(const std::vector<Vec3>& poly) {
  double s = 0;
  for (const Vec3& v : poly) s = std::max(s, (v - poly[0]).norm());
  return s;
}

// True when P lies on the plane of the polygon (relative tolerance 1e-12 of its size), or the
// polygon has no plane (zero area).
bool on_polygon_plane(const std::vector<Vec3>& poly, const Vec3& P) {
  const Vec3 nv = newell_vector(poly);
  const double len = nv.norm();
  if (!(len > 0)) return true;
  const double size = polygon_size(poly);
  // Distance of P from the plane through the vertices' centroid.
  Vec3 c = Vec3::Zero();
  for (const Vec3& v : poly) c += v;
  c /= static_cast<double>(poly.size());
  const double d = std::abs(nv.dot(P - c)) / len;
  return d <= 1e-12 * std::max(size, (P - c).norm());
}

}  // namespace

// Half the unit roundoff of double, 2^-53: the rounding scale's unit (irradiance.h).
constexpr double kHalfUlp = 0x1p-53;

double polygon_irradiance_factor_unclipped(const std::vector<Vec3>& poly, const Vec3& P, const Vec3& n,
                                           double* rounding) {
  const size_t m = poly.size();
  if (m < 3) return 0.0;
  double sum = 0.0, magnitude = 0.0;
  for (size_t k = 0; k < m; ++k) {
    const Vec3 a = poly[k] - P;
    const Vec3 b = poly[(k + 1) % m] - P;
    // b x a: a polygon CCW about its normal, facing P, has all these pointing towards the
    // receiver's side, so the sum is positive.
    const Vec3 c = b.cross(a);
    const double cn = c.norm();
    if (!(cn > 0)) continue;  // P collinear with the edge: no plane, no contribution
    const double gamma = std::atan2(cn, a.dot(b));
    sum += gamma * (c.dot(n) / cn);
    magnitude += 1.0 + gamma;
  }
  if (rounding) *rounding += 0.5 * kHalfUlp * magnitude;
  return 0.5 * sum;
}

double polygon_irradiance_factor(const std::vector<Vec3>& poly, const Vec3& P, const Vec3& n, double* rounding) {
  if (poly.size() < 3) return 0.0;
  if (rounding) *rounding += 0.5 * kHalfUlp * double(poly.size());
  if (on_polygon_plane(poly, P)) return 0.0;
  const std::vector<Vec3> clipped = clip_polygon_to_halfspace(poly, n, n.dot(P));
  if (clipped.size() < 3) return 0.0;
  return polygon_irradiance_factor_unclipped(clipped, P, n, rounding);
}

double polygon_irradiance_factor(const PolygonWithHoles& poly, const Vec3& P, const Vec3& n, double* rounding) {
  double f = polygon_irradiance_factor(poly.outer, P, n, rounding);
  const Vec3 outer_dir = newell_vector(poly.outer);
  for (const std::vector<Vec3>& h : poly.holes) {
    const double fh = polygon_irradiance_factor(h, P, n, rounding);
    f += newell_vector(h).dot(outer_dir) < 0 ? fh : -fh;
  }
  return f;
}

double emitter_irradiance_factor(const std::vector<Vec3>& vertices, const Vec3& normal, double offset, const Vec3& P,
                                 const Vec3& n) {
  if (!(normal.dot(P) - offset > 0)) return 0;
  return polygon_irradiance_factor(vertices, P, n);
}

}  // namespace penumbra
