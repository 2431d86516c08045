// Pixels as integrals over their area (pbrt's film model): a half-plane edge converges to the
// covered fraction under each filter; Monte Carlo stratified over pixel and light converges
// faster than 1/sqrt(N) on penumbra pixels; adaptive sampling of the exact methods matches full
// sampling; output is the same for any thread count; crops equal the full image's pixels.
// Oracles: exact polygon clipping of the pixel square, quadrature of the filter, the explicit
// method integrated over the pixel with 4096 samples, full sampling.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "accel/ray_tracer.h"
#include "geometry/polygon.h"
#include "render/camera.h"
#include "render/estimator.h"
#include "render/mesh_estimator.h"
#include "render/pixel_sampler.h"
#include "render/renderer.h"
#include "scene/builder.h"
#include "scene/builtin.h"
#include "util/random.h"

#include <nlohmann/json.hpp>

#include "../cli/test_support.h"
#include "scene/error.h"

namespace penumbra {
namespace {

// A camera at the origin looking down +z at a huge emitter (radiance 1) on z = 10 bounded by
// one straight edge: x cos(t) + y sin(t) >= c. Seen directly, it is a half-plane in the image.
struct HalfPlane {
  double t = 0.37, c = 0.3;
  Scene scene;
  HalfPlane() {
    SceneBuilder b("half-plane");
    const ObjectId dummy = b.add_object("elsewhere", RGB::Constant(0.5), false);
    b.add_polygon(dummy, {{-1, -1, -5}, {1, -1, -5}, {1, 1, -5}}, "");  // behind the camera
    const Vec2 n(std::cos(t), std::sin(t)), u(-n.y(), n.x());
    const double big = 1000;
    const Vec2 p0 = c * n - big * u, p1 = c * n + big * u, p2 = p1 + big * n, p3 = p0 + big * n;
    std::vector<Vec3> v{{p0.x(), p0.y(), 10}, {p1.x(), p1.y(), 10}, {p2.x(), p2.y(), 10}, {p3.x(), p3.y(), 10}};
    if ((v[1] - v[0]).cross(v[2] - v[0]).z() > 0) std::reverse(v.begin(), v.end());  // face the camera (-z)
    b.add_emitter("light", v, RGB::Constant(1.0), "");
    Camera cam;
    cam.eye = Vec3::Zero(), cam.target = Vec3(0, 0, 1), cam.up = Vec3(0, 1, 0), cam.fov_deg = 8;
    b.add_camera(cam);
    scene = b.build();
  }
  // The edge in raster coordinates: a.x + b.y >= d on the lit side.
  void raster_line(int w, int h, double& a, double& bb, double& d) const {
    const PinholeCamera cam(scene.cameras.front(), w, h);
    const Vec2 n(std::cos(t), std::sin(t)), u(-n.y(), n.x());
    Vec2 r0, r1, rin;
    const Vec2 q0 = c * n - 0.5 * u, q1 = c * n + 0.5 * u, qi = (c + 0.5) * n;
    cam.project({q0.x(), q0.y(), 10}, r0), cam.project({q1.x(), q1.y(), 10}, r1),
        cam.project({qi.x(), qi.y(), 10}, rin);
    const Vec2 dir = r1 - r0;
    a = -dir.y(), bb = dir.x(), d = a * r0.x() + bb * r0.y();
    if (a * rin.x() + bb * rin.y() < d) a = -a, bb = -bb, d = -d;
  }
};

// The filter-weighted covered fraction at pixel (x, y): exact clipping for the box of radius
// 0.5, midpoint quadrature over the filter's support otherwise.
double covered(const PixelFilter& f, double a, double b, double d, int x, int y) {
  const double cx = x + 0.5, cy = y + 0.5;
  if (f.kind == PixelFilter::Kind::Box && f.radius == 0.5) {
    const std::vector<Vec3> sq{
        {cx - 0.5, cy - 0.5, 0}, {cx + 0.5, cy - 0.5, 0}, {cx + 0.5, cy + 0.5, 0}, {cx - 0.5, cy + 0.5, 0}};
    const auto in = clip_polygon_to_halfspace(sq, Vec3(a, b, 0), d);
    return in.size() < 3 ? 0.0 : polygon_area(in);
  }
  // pbrt's filters are separable: weight(dx, dy) = g(dx) g(dy) / g(0).
  const int m = 800;
  std::vector<double> g(m), off(m);
  for (int i = 0; i < m; ++i)
    off[size_t(i)] = f.radius * (2.0 * (i + 0.5) / m - 1.0), g[size_t(i)] = f.weight(off[size_t(i)], 0);
  double wsum = 0, csum = 0;
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < m; ++i) {
      const double w = g[size_t(i)] * g[size_t(j)];
      wsum += w;
      if (a * (cx + off[size_t(i)]) + b * (cy + off[size_t(j)]) >= d) csum += w;
    }
  return csum / wsum;
}

void expect_half_plane_converges(const PixelFilter& filter) {
  const HalfPlane hp;
  const RayTracer tracer(hp.scene);
  RenderOptions o;
  o.method = "primary";
  o.width = o.height = 24;
  o.filter = filter;
  double a, b, d;
  hp.raster_line(o.width, o.height, a, b, d);
  std::vector<double> truth(size_t(o.width) * o.height);
  int edge = 0;
  for (int y = 0; y < o.height; ++y)
    for (int x = 0; x < o.width; ++x) {
      truth[size_t(y) * o.width + x] = covered(filter, a, b, d, x, y);
      edge += truth[size_t(y) * o.width + x] > 0.02 && truth[size_t(y) * o.width + x] < 0.98;
    }
  ASSERT_GT(edge, 20);
  std::vector<double> err;
  for (int n : {4, 16, 64, 256, 1024}) {
    o.spp = n;
    double sum = 0, worst = 0;
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      o.seed = seed;
      const Image img = render(hp.scene, tracer, nullptr, o, nullptr);
      for (int y = 0; y < o.height; ++y)
        for (int x = 0; x < o.width; ++x) {
          const double t = truth[size_t(y) * o.width + x];
          const double e = std::abs(img.at(x, y)[0] - t);
          if (t <= 0.02 || t >= 0.98) {
            // Pixels the filter keeps away from the edge see only the light or nothing.
            if (t == 0 || t == 1) EXPECT_LT(e, 1e-6) << filter.name() << " pixel " << x << "," << y;
            continue;
          }
          sum += e * e, worst = std::max(worst, e);
        }
    }
    err.push_back(std::sqrt(sum / (3.0 * edge)));
    std::printf("%s N=%4d: RMS error of the covered fraction over %d edge pixels %.5f (worst %.4f)\n",
                filter.name().c_str(), n, edge, err.back(), worst);
  }
  for (size_t i = 1; i < err.size(); ++i) EXPECT_LT(err[i], err[i - 1]) << filter.name() << " step " << i;
  EXPECT_LT(err.back(), 0.004) << filter.name();
  EXPECT_LT(err.back(), err.front() / 20) << filter.name();  // 256x the samples
}

TEST(AntiAliasing, HalfPlaneEdgeConvergesToCoveredFractionBox) {
  expect_half_plane_converges(PixelFilter::make("box"));
}
TEST(AntiAliasing, HalfPlaneEdgeConvergesToCoveredFractionGaussian) {
  expect_half_plane_converges(PixelFilter::make("gaussian"));
}
TEST(AntiAliasing, HalfPlaneEdgeConvergesToCoveredFractionWideBox) {
  expect_half_plane_converges(PixelFilter::make("box", 1.5));
}

// The Owen-scrambled Sobol' points: the pixel dimensions (0, 1) form a (0, 2)-sequence (every
// prefix of 4^k points has one point per cell of a 2^k x 2^k grid); the light dimensions (2, 3)
// have t = 1 (one per cell of a 4 x 4 and an 8 x 8 grid at 16 and 64 points); all four
// together put 16 points one per cell of the 2 x 2 x 2 x 2 grid.
TEST(AntiAliasing, PixelSamplesAreStratified) {
  const PixelSampler s(64, 7);
  const auto count = [&](int m, int g, bool light) {
    std::vector<int> cells(size_t(g) * g, 0);
    for (int i = 0; i < m; ++i) {
      const Vec2 p = light ? s.light(3, 5, i, 1) : s.position(3, 5, i);
      EXPECT_TRUE(p.x() >= 0 && p.x() < 1 && p.y() >= 0 && p.y() < 1);
      ++cells[size_t(int(p.y() * g) * g + int(p.x() * g))];
    }
    return *std::max_element(cells.begin(), cells.end());
  };
  EXPECT_EQ(count(4, 2, false), 1);
  EXPECT_EQ(count(16, 4, false), 1);
  EXPECT_EQ(count(64, 8, false), 1);
  EXPECT_EQ(count(16, 4, true), 1);
  EXPECT_EQ(count(64, 8, true), 1);
  std::vector<int> cells(16, 0);
  for (int i = 0; i < 16; ++i) {
    const Vec2 p = s.position(3, 5, i), l = s.light(3, 5, i, 0);
    ++cells[size_t(int(2 * p.x()) * 8 + int(2 * p.y()) * 4 + int(2 * l.x()) * 2 + int(2 * l.y()))];
  }
  EXPECT_EQ(*std::max_element(cells.begin(), cells.end()), 1);
  // Another pixel, another scramble; another emitter, another light pattern.
  EXPECT_NE(s.position(3, 5, 0), s.position(4, 5, 0));
  EXPECT_NE(s.light(3, 5, 0, 0), s.light(3, 5, 0, 1));
}

// The exact value of pixel (x, y): the explicit method integrated over the pixel's area with
// 4096 stratified samples (box filter), at image size w x h.
double explicit_pixel(const Scene& scene, const RayTracer& tracer, const IrradianceEstimator& ex, int w, int h, int x,
                      int y) {
  const PinholeCamera cam(scene.cameras.front(), w, h);
  const PixelSampler s(4096, 99);
  double sum = 0;
  EstimatorCounters c;
  for (int i = 0; i < s.count(); ++i) {
    const Vec2 off = s.position(x, y, i);
    const Ray r = cam.ray(x + off.x(), y + off.y());
    const Hit hit = tracer.intersect(r.origin, r.dir, 0.0, INFINITY);
    ShadingPoint sp;
    if (!hit.hit || !shading_point_from_hit(scene, hit.polygon, hit.point, r.dir, sp)) continue;
    Pcg32 rng(1, 1);
    sum += ex.estimate(sp, rng, c).value.mean();
  }
  return sum / s.count();
}

// Monte Carlo on penumbra pixels: the error of the pixel over seeds falls faster than 1/sqrt(N)
// (a stratified estimator), measured against the explicit method integrated over the pixel.
TEST(AntiAliasing, MonteCarloPenumbraPixelsConvergeLikeAStratifiedEstimator) {
  const Scene scene = make_builtin_scene("table");
  const RayTracer tracer(scene);
  const auto ex = make_estimator("explicit", scene, tracer, 1);
  const auto mc = make_estimator("mc", scene, tracer, 1);
  RenderOptions o;
  o.width = o.height = 24;
  o.quantity = Quantity::Irradiance;
  o.spp = 16;
  const Image look = render(scene, tracer, ex.get(), o, nullptr);
  double peak = 0;
  for (const RGB& p : look.pixels()) peak = std::max(peak, p.mean());
  // Penumbra pixels: partly lit, all of the pixel on one polygon (its corners' rays agree).
  const PinholeCamera cam(scene.cameras.front(), o.width, o.height);
  std::vector<std::array<int, 2>> pix;
  for (int y = 0; y < o.height && pix.size() < 8; ++y)
    for (int x = 0; x < o.width && pix.size() < 8; ++x) {
      const double v = look.at(x, y).mean();
      if (v < 0.15 * peak || v > 0.6 * peak) continue;
      PolygonId poly = -2;
      bool one = true;
      for (int k = 0; k < 4; ++k) {
        const Ray r = cam.ray(x + (k & 1), y + (k >> 1));
        const Hit h = tracer.intersect(r.origin, r.dir, 0.0, INFINITY);
        const PolygonId q = h.hit ? h.polygon : -1;
        one &= poly == -2 || q == poly;
        poly = q;
      }
      if (one && poly >= 0) pix.push_back({x, y});
    }
  ASSERT_GE(pix.size(), 4u);
  std::vector<double> truth;
  for (const auto& p : pix) truth.push_back(explicit_pixel(scene, tracer, *ex, o.width, o.height, p[0], p[1]));
  const std::vector<int> ns{16, 64, 256, 1024};
  std::vector<double> err;
  for (int n : ns) {
    o.spp = n;
    double sum = 0;
    const int seeds = 6;
    for (int seed = 1; seed <= seeds; ++seed) {
      o.seed = uint64_t(seed) * 1000 + uint64_t(n);
      const Image img = render(scene, tracer, mc.get(), o, nullptr);
      for (size_t i = 0; i < pix.size(); ++i)
        sum += std::pow((img.at(pix[i][0], pix[i][1]).mean() - truth[i]) / truth[i], 2);
    }
    err.push_back(std::sqrt(sum / double(seeds * pix.size())));
    std::printf("mc N=%4d: relative RMS error over %zu penumbra pixels %.5f\n", n, pix.size(), err.back());
  }
  // Least-squares slope of log error against log N; 1/sqrt(N) is -0.5.
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (size_t i = 0; i < ns.size(); ++i) {
    const double lx = std::log(double(ns[i])), ly = std::log(err[i]);
    sx += lx, sy += ly, sxx += lx * lx, sxy += lx * ly;
  }
  const double k = double(ns.size()), slope = (k * sxy - sx * sy) / (k * sxx - sx * sx);
  std::printf("mc error ~ N^%.3f\n", slope);
  EXPECT_LT(slope, -0.65);
}

double relative_rmse(const Image& a, const Image& b) {
  double mean = 0;
  for (const RGB& p : b.pixels()) mean += p.mean();
  mean /= double(b.pixels().size());
  return rmse(a, b) / mean;
}

void expect_adaptive_matches_full(const Scene& scene, const RayTracer& tracer, const IrradianceEstimator* est, int w,
                                  int h, int spp, double max_fraction, const std::string& what) {
  RenderOptions o;
  o.width = w, o.height = h, o.spp = spp, o.threads = 2;
  RenderStats sa, sf;
  o.adaptive = true;
  const Image a = render(scene, tracer, est, o, &sa);
  o.adaptive = false;
  const Image f = render(scene, tracer, est, o, &sf);
  const double e = relative_rmse(a, f);
  std::printf(
      "%s: adaptive vs full at N=%d: relative RMSE %.2e, %.2f samples per pixel (full %.0f), %ld of %ld pixels "
      "refined\n",
      what.c_str(), spp, e, sa.samples_per_pixel(), sf.samples_per_pixel(), sa.pixels_refined, sa.pixels_sampled);
  EXPECT_LT(e, 1e-3) << what;
  EXPECT_LT(sa.samples_per_pixel(), max_fraction * sf.samples_per_pixel()) << what;
  EXPECT_DOUBLE_EQ(sf.samples_per_pixel(), double(spp));
}

TEST(AntiAliasing, AdaptiveMatchesFullSamplingMesh) {
  for (const char* name : {"cornell", "table"}) {
    const Scene scene = make_builtin_scene(name);
    const RayTracer tracer(scene);
    MeshForRendering mesh;
    const auto est = mesh.build(scene, tracer, BpMethod::Incremental, 2);
    expect_adaptive_matches_full(scene, tracer, est.get(), 96, 96, 64, 0.5, std::string("mesh ") + name);
  }
}

// At 32 x 32 most pixels of these scenes straddle an edge: fewer samples, but not many fewer.
TEST(AntiAliasing, AdaptiveMatchesFullSamplingExplicit) {
  for (const char* name : {"cornell", "table"}) {
    const Scene scene = make_builtin_scene(name);
    const RayTracer tracer(scene);
    const auto est = make_estimator("explicit", scene, tracer, 1);
    expect_adaptive_matches_full(scene, tracer, est.get(), 32, 32, 16, 0.9, std::string("explicit ") + name);
  }
}

// Same seed: identical images with 1 and 2 threads (adaptive, wide filter, mc and exact), and a
// crop window is exactly that part of the full image.
TEST(AntiAliasing, DeterministicForASeedAndCropsEqualTheFullImage) {
  const Scene scene = make_builtin_scene("simple");
  const RayTracer tracer(scene);
  MeshForRendering mesh;
  const auto est_mesh = mesh.build(scene, tracer, BpMethod::Incremental, 2);
  const auto mc = make_estimator("mc", scene, tracer, 1);
  for (const IrradianceEstimator* est : {est_mesh.get(), mc.get()}) {
    RenderOptions o;
    o.width = 40, o.height = 30, o.spp = 16, o.filter = PixelFilter::make("gaussian");
    o.threads = 1;
    const Image a = render(scene, tracer, est, o, nullptr);
    o.threads = 2;
    const Image b = render(scene, tracer, est, o, nullptr);
    EXPECT_EQ(rmse(a, b), 0.0) << est->name();
    o.crop = {7, 5, 20, 11};
    const Image c = render(scene, tracer, est, o, nullptr);
    ASSERT_EQ(c.width(), 20);
    ASSERT_EQ(c.height(), 11);
    double worst = 0;
    for (int y = 0; y < c.height(); ++y)
      for (int x = 0; x < c.width(); ++x) worst = std::max(worst, (c.at(x, y) - a.at(x + 7, y + 5)).abs().maxCoeff());
    // The same samples, the same adaptive decisions (pass 1 covers a ring around the crop).
    double peak = 0;
    for (const RGB& p : a.pixels()) peak = std::max(peak, p.maxCoeff());
    EXPECT_LT(worst, 1e-9 * peak) << est->name();
    o.crop = {30, 5, 20, 11};
    EXPECT_THROW(render(scene, tracer, est, o, nullptr), InputError);
  }
}

}  // namespace
}  // namespace penumbra

namespace penumbra {
namespace {

// `render --stats` keeps its keys and adds spp, samples_taken and filter; `compare
// --exclude-emitters` leaves the light's pixels out.
TEST(AntiAliasingCli, StatsReportSamplesAndFilter) {
  const std::string d = penumbra::testing::temp_dir("aa-stats");
  const auto r = penumbra::testing::run_penumbra(
      "render builtin:cornell --method mesh --spp 16 --filter gaussian --width 24 --height 24 --stats " + d +
          "/s.json -o " + d + "/a.exr",
      d);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(penumbra::testing::slurp(d + "/s.json"));
  EXPECT_EQ(j.at("spp"), 16);
  EXPECT_EQ(j.at("filter"), "gaussian");
  EXPECT_GT(j.at("samples_taken").get<double>(), 4.0);
  EXPECT_LT(j.at("samples_taken").get<double>(), 16.0);
  for (const char* key : {"method", "render_s", "primary_rays", "shaded_points", "mesh_s", "bp_s"})
    EXPECT_TRUE(j.contains(key)) << key;
  const auto c =
      penumbra::testing::run_penumbra("compare " + d + "/a.exr " + d + "/a.exr --exclude-emitters builtin:cornell", d);
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const auto cj = nlohmann::json::parse(c.out);
  EXPECT_EQ(cj.at("rmse"), 0.0);
  EXPECT_LT(cj.at("pixels").get<long>(), 24 * 24);
  EXPECT_GT(cj.at("pixels").get<long>(), 24 * 24 / 2);
}

}  // namespace
}  // namespace penumbra
