// The exact explicit method (paper §4) against seeded Monte Carlo with honest error
// bars, at random receiver points of builtin scenes, and as whole images. MC is an independent
// oracle: it knows nothing of backprojections, only shadow rays.
#include <gtest/gtest.h>

#include <cmath>

#include "accel/ray_tracer.h"
#include "render/estimator.h"
#include "render/renderer.h"
#include "scene/builtin.h"
#include "util/random.h"

namespace penumbra {
namespace {

// Random points on receiver polygons (area-weighted), on a receiving side.
std::vector<ShadingPoint> random_receiver_points(const Scene& s, int count, uint64_t seed) {
  Pcg32 rng(seed, 7);
  double total = 0;
  std::vector<double> cdf;
  for (const Polygon& p : s.polygons) cdf.push_back(total += p.area);
  std::vector<ShadingPoint> pts;
  while (int(pts.size()) < count) {
    const double t = rng.uniform() * total;
    const PolygonId id = PolygonId(std::upper_bound(cdf.begin(), cdf.end(), t) - cdf.begin());
    const Polygon& p = s.polygons[std::min<size_t>(id, s.polygons.size() - 1)];
    // Rejection-sample the polygon's bounding box in its plane (it may be non-convex).
    const Vec3 u = (s.vertex(p, 1) - s.vertex(p, 0)).normalized(), v = p.normal.cross(u);
    double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
    for (int i = 0; i < int(p.vertices.size()); ++i) {
      const Vec3 d = s.vertex(p, i) - s.vertex(p, 0);
      lo[0] = std::min(lo[0], d.dot(u)), hi[0] = std::max(hi[0], d.dot(u));
      lo[1] = std::min(lo[1], d.dot(v)), hi[1] = std::max(hi[1], d.dot(v));
    }
    for (int tries = 0; tries < 64; ++tries) {
      const double a = lo[0] + (hi[0] - lo[0]) * (0.02 + 0.96 * rng.uniform());
      const double b = lo[1] + (hi[1] - lo[1]) * (0.02 + 0.96 * rng.uniform());
      bool inside = false;
      const size_t m = p.vertices.size();
      for (size_t i = 0, j = m - 1; i < m; j = i++) {
        const Vec3 di = s.vertex(p, int(i)) - s.vertex(p, 0), dj = s.vertex(p, int(j)) - s.vertex(p, 0);
        const double yi = di.dot(v) - b, yj = dj.dot(v) - b;
        if ((yi > 0) != (yj > 0)) {
          const double xi = di.dot(u), xj = dj.dot(u);
          if (xi + (xj - xi) * (0 - yi) / (yj - yi) > a) inside = !inside;
        }
      }
      if (!inside) continue;
      Vec3 n = p.normal;
      if (s.objects[p.object].two_sided && rng.uniform() < 0.5) n = -n;
      pts.push_back({s.vertex(p, 0) + a * u + b * v, n, PolygonId(&p - s.polygons.data())});
      break;
    }
  }
  return pts;
}

void expect_explicit_within_mc_error(const std::string& name) {
  const Scene scene = make_builtin_scene(name);
  const RayTracer tracer(scene);
  const auto exact = make_estimator("explicit", scene, tracer, 0);
  const auto mc = make_estimator("mc", scene, tracer, 102400);  // >= 10^5 samples per emitter
  const auto pts = random_receiver_points(scene, 200, 42);
  int lit = 0, failures = 0;
  double max_sigma = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    Pcg32 rng(1234, i);
    EstimatorCounters c;
    const Estimate e = exact->estimate(pts[i], rng, c);
    const Estimate m = mc->estimate(pts[i], rng, c);
    for (int ch = 0; ch < 3; ++ch) {
      ASSERT_TRUE(std::isfinite(e.value[ch]));
      const double diff = std::abs(e.value[ch] - m.value[ch]);
      const double tol = 4 * m.stderr_[ch] + 1e-12 * (1 + std::abs(m.value[ch]));
      if (m.stderr_[ch] > 0) max_sigma = std::max(max_sigma, diff / m.stderr_[ch]);
      if (diff > tol) {
        ++failures;
        ADD_FAILURE() << name << " point " << i << " (" << pts[i].p.transpose() << ") channel " << ch << ": explicit "
                      << e.value[ch] << " mc " << m.value[ch] << " +- " << m.stderr_[ch];
      }
    }
    lit += e.value.maxCoeff() > 0;
  }
  EXPECT_EQ(failures, 0);
  EXPECT_GT(lit, 50) << "too few lit points for a meaningful comparison";
  ::testing::Test::RecordProperty("max_sigma", std::to_string(max_sigma));
  std::printf("%s: max |explicit - mc| / stderr = %.2f over %d lit points\n", name.c_str(), max_sigma, lit);
}

TEST(ExplicitVsMonteCarlo, TableRandomPoints) { expect_explicit_within_mc_error("table"); }
TEST(ExplicitVsMonteCarlo, CornellRandomPoints) { expect_explicit_within_mc_error("cornell"); }

// Whole images: the explicit render is the mean of the mc renders, so its distance to one mc
// image is the mc noise alone (RMSE(mc1, mc2) / sqrt 2); a bias would add to it.
TEST(ExplicitVsMonteCarlo, CornellImagesAgreeWithinNoise) {
  const Scene scene = make_builtin_scene("cornell");
  const RayTracer tracer(scene);
  RenderOptions o;
  o.width = o.height = 48;
  o.quantity = Quantity::Irradiance;
  o.spp = 16;  // per pixel for both: the mc images are the explicit one plus light-sampling noise
  const auto exact = make_estimator("explicit", scene, tracer, 0);
  const auto mc = make_estimator("mc", scene, tracer, 64);
  const Image ex = render(scene, tracer, exact.get(), o, nullptr);
  o.seed = 1;
  const Image m1 = render(scene, tracer, mc.get(), o, nullptr);
  o.seed = 2;
  const Image m2 = render(scene, tracer, mc.get(), o, nullptr);
  const double noise = rmse(m1, m2) / std::sqrt(2.0);
  ASSERT_GT(noise, 0);
  EXPECT_LT(rmse(ex, m1), 1.25 * noise);
  EXPECT_LT(rmse(ex, m2), 1.25 * noise);
  double sum_ex = 0, sum_mc = 0;
  for (size_t i = 0; i < ex.pixels().size(); ++i)
    sum_ex += ex.pixels()[i].sum(), sum_mc += 0.5 * (m1.pixels()[i] + m2.pixels()[i]).sum();
  EXPECT_NEAR(sum_mc / sum_ex, 1.0, 0.01);
}

// The Cornell box must show its red and green walls: images are RGB.
TEST(Render, CornellShowsRedAndGreenWalls) {
  const Scene scene = make_builtin_scene("cornell");
  const RayTracer tracer(scene);
  RenderOptions o;
  o.width = o.height = 32;
  o.spp = 1;
  const auto exact = make_estimator("explicit", scene, tracer, 0);
  const Image img = render(scene, tracer, exact.get(), o, nullptr);
  bool red = false, green = false;
  for (const RGB& p : img.pixels()) {
    red |= p[0] > 2 * p[1] && p[0] > 2 * p[2] && p[0] > 0;
    green |= p[1] > 2 * p[0] && p[1] > 2 * p[2] && p[1] > 0;
  }
  EXPECT_TRUE(red);
  EXPECT_TRUE(green);
}

// Same seed, different thread counts: identical mc images.
TEST(Render, MonteCarloIsDeterministicForASeed) {
  const Scene scene = make_builtin_scene("simple");
  const RayTracer tracer(scene);
  RenderOptions o;
  o.width = o.height = 24;
  const auto mc = make_estimator("mc", scene, tracer, 16);
  o.threads = 1;
  const Image a = render(scene, tracer, mc.get(), o, nullptr);
  o.threads = 2;
  const Image b = render(scene, tracer, mc.get(), o, nullptr);
  EXPECT_EQ(rmse(a, b), 0.0);
}

}  // namespace
}  // namespace penumbra
