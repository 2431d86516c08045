// Fig. 10's story in numbers (paper §5.2): interpolant domains (tensor-product / quadratic),
// triangles sent to the bake at several --max-error values, bake time, and the image error of
// each against the exact image (`render --method explicit`), for the scenes named on the command
// line. The baked image is what Gouraud shading shows: every pixel's primary hit takes the
// barycentric interpolation of the vertex colours of the baked triangle it falls in.
//
//   build/bench_bake_fig10 [--width W] [--height H] [--runs R] SCENE...   (default table, 2desks-2chairs)
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>

#include "accel/ray_tracer.h"
#include "geometry/polygon.h"
#include "interp/bake.h"
#include "io/image.h"
#include "io/scene_loader.h"
#include "render/interp_estimator.h"
#include "render/renderer.h"

using namespace penumbra;

namespace {

double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The baked triangles of each (polygon, side), found through a uniform grid in the polygon's
// drop-axis frame.
class BakedLookup {
 public:
  BakedLookup(const Scene& scene, const BakedScene& b) : scene_(scene) {
    for (const BakedMesh& m : b.meshes)
      for (size_t t = 0; t < m.triangles(); ++t) sides_[{m.polygon[t], m.side[t]}].tris.push_back({&m, t});
    for (auto& [key, s] : sides_) {
      const DropAxisFrame f(scene.polygons[key.first].normal);
      for (const auto& [m, t] : s.tris)
        for (int k = 0; k < 3; ++k) {
          const Vec2 q = f.to2(pos(*m, t, k));
          s.lo = s.lo.cwiseMin(q), s.hi = s.hi.cwiseMax(q);
        }
      s.n = std::clamp(int(std::sqrt(double(s.tris.size()))), 1, 512);
      s.cells.assign(size_t(s.n) * s.n, {});
      for (size_t i = 0; i < s.tris.size(); ++i) {
        Vec2 lo = Vec2::Constant(INFINITY), hi = -lo;
        for (int k = 0; k < 3; ++k) {
          const Vec2 q = f.to2(pos(*s.tris[i].first, s.tris[i].second, k));
          lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
        }
        const auto [x0, y0] = s.cell(lo);
        const auto [x1, y1] = s.cell(hi);
        for (int y = y0; y <= y1; ++y)
          for (int x = x0; x <= x1; ++x) s.cells[size_t(y) * s.n + x].push_back(int(i));
      }
    }
  }
  // Outgoing radiance at p of polygon's side facing n.
  RGB radiance(PolygonId poly, const Vec3& p, const Vec3& n) const {
    const auto it = sides_.find({poly, n.dot(scene_.polygons[poly].normal) > 0 ? 1 : -1});
    if (it == sides_.end()) return RGB::Zero();
    const Side& s = it->second;
    const DropAxisFrame f(scene_.polygons[poly].normal);
    const Vec2 q = f.to2(p);
    const auto [x, y] = s.cell(q);
    int best = -1;
    double best_min = -INFINITY;
    for (int i : s.cells[size_t(y) * s.n + x]) {
      const auto& [m, t] = s.tris[i];
      const Vec2 a = f.to2(pos(*m, t, 0)), b = f.to2(pos(*m, t, 1)), c = f.to2(pos(*m, t, 2));
      const double det = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
      if (det == 0) continue;
      const double l1 = ((q - a).x() * (c - a).y() - (q - a).y() * (c - a).x()) / det;
      const double l2 = ((b - a).x() * (q - a).y() - (b - a).y() * (q - a).x()) / det;
      const double mn = std::min({1 - l1 - l2, l1, l2});
      if (mn > best_min) best_min = mn, best = i;
      if (mn >= 0) break;
    }
    if (best < 0) return RGB::Zero();
    return baked_value(*s.tris[best].first, s.tris[best].second, p);
  }

 private:
  static Vec3 pos(const BakedMesh& m, size_t t, int k) {
    const auto& v = m.positions[m.indices[3 * t + k]];
    return Vec3(v[0], v[1], v[2]);
  }
  struct Side {
    std::vector<std::pair<const BakedMesh*, size_t>> tris;
    Vec2 lo = Vec2::Constant(INFINITY), hi = Vec2::Constant(-INFINITY);
    int n = 1;
    std::vector<std::vector<int>> cells;
    std::pair<int, int> cell(const Vec2& q) const {
      const Vec2 d = hi - lo;
      return {std::clamp(int(d.x() > 0 ? (q.x() - lo.x()) / d.x() * n : 0), 0, n - 1),
              std::clamp(int(d.y() > 0 ? (q.y() - lo.y()) / d.y() * n : 0), 0, n - 1)};
    }
  };
  const Scene& scene_;
  std::map<std::pair<PolygonId, int>, Side> sides_;
};

// The renderer multiplies E by rho/pi: hand it pi/rho times the baked radiance.
class BakedEstimator final : public IrradianceEstimator {
 public:
  BakedEstimator(const Scene& s, const BakedLookup& l) : scene_(s), lookup_(l) {}
  std::string name() const override { return "baked"; }
  bool exact() const override { return false; }
  Estimate estimate(const ShadingPoint& x, Pcg32&, EstimatorCounters&) const override {
    Estimate e;
    const RGB rho = scene_.objects[scene_.polygons[x.polygon].object].reflectance;
    e.value = (lookup_.radiance(x.polygon, x.p, x.n) * M_PI / rho.max(1e-12));
    return e;
  }

 private:
  const Scene& scene_;
  const BakedLookup& lookup_;
};

double relative_rmse(const Image& a, const Image& ref) {
  double mean = 0;
  for (const RGB& p : ref.pixels()) mean += p.mean();
  mean /= double(ref.pixels().size());
  return rmse(a, ref) / mean;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  int width = 512, height = 384, runs = 3;
  std::vector<std::string> scenes;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--width") && i + 1 < argc)
      width = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--height") && i + 1 < argc)
      height = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--runs") && i + 1 < argc)
      runs = std::atoi(argv[++i]);
    else
      scenes.push_back(argv[i]);
  }
  if (scenes.empty()) scenes = {"builtin:table", "builtin:2desks-2chairs"};
  std::printf(
      "| scene | mesh + bp s | interp s | tensor domains (degrees) | quadratic triangles | --max-error | baked "
      "triangles | bake s | baked vs exact | interp vs exact | mesh vs exact |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const std::string& spec : scenes) {
    const Scene scene = load_scene(spec);
    const RayTracer tracer(scene);
    RenderOptions ro;
    ro.width = width, ro.height = height;
    const auto exp = make_estimator("explicit", scene, tracer, 1);
    const Image exact = render(scene, tracer, exp.get(), ro, nullptr);
    std::vector<double> t_mesh, t_interp;
    InterpForRendering ir;
    std::unique_ptr<IrradianceEstimator> est;
    for (int r = 0; r < runs; ++r) {
      ir = InterpForRendering();
      const auto t0 = std::chrono::steady_clock::now();
      est = ir.build(scene, tracer, BpMethod::Incremental, InterpolantOptions());
      t_interp.push_back(ir.stats.time_s);
      t_mesh.push_back(seconds(t0) - ir.stats.time_s);
    }
    const auto mesh_est = make_mesh_estimator(scene, ir.mesh.dm, ir.mesh.bps);
    const double e_interp = relative_rmse(render(scene, tracer, est.get(), ro, nullptr), exact);
    const double e_mesh = relative_rmse(render(scene, tracer, mesh_est.get(), ro, nullptr), exact);
    std::string degrees;
    for (const auto& [d, n] : ir.stats.tensor_degrees)
      degrees += (degrees.empty() ? "" : " ") + std::to_string(d) + ":" + std::to_string(n);
    for (double e : {0.02, 0.005, 0.00125}) {
      BakeOptions bo;
      bo.max_error = e;
      std::vector<double> t_bake;
      BakedScene baked;
      for (int r = 0; r < runs; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        baked = bake(scene, ir.interpolants, bo, nullptr);
        t_bake.push_back(seconds(t0));
      }
      const BakedLookup lookup(scene, baked);
      const BakedEstimator be(scene, lookup);
      const double e_baked = relative_rmse(render(scene, tracer, &be, ro, nullptr), exact);
      std::printf("| %s | %.3f | %.3f | %ld (%s) | %ld | %g | %ld | %.3f | %.2f %% | %.2f %% | %.2f %% |\n",
                  spec.c_str(), median(t_mesh), median(t_interp), ir.stats.tensor_domains, degrees.c_str(),
                  ir.stats.quadratic_triangles, e, baked.triangles(), median(t_bake), 100 * e_baked, 100 * e_interp,
                  100 * e_mesh);
      std::fflush(stdout);
    }
  }
  return 0;
}
