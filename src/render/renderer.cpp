#include "render/renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "accel/ray_tracer.h"
#include "geometry/polygon.h"
#include "geometry/predicates.h"
#include "render/camera.h"
#include "scene/error.h"
#include "util/progress.h"
#include "util/random.h"

namespace penumbra {

bool shading_point_from_hit(const Scene& scene, PolygonId polygon, const Vec3& p, const Vec3& ray_dir,
                            ShadingPoint& out) {
  const Polygon& poly = scene.polygons[polygon];
  Vec3 n = poly.normal;
  if (n.dot(ray_dir) > 0) {
    if (!scene.receives_on_back(polygon)) return false;
    n = -n;
  }
  out = {p, n, polygon};
  return true;
}

namespace {

// The emitters' front faces as primary rays see them, each projected once per render into a
// 2-D frame of its plane (origin at its first vertex), so the per-ray test allocates nothing.
class EmitterFronts {
 public:
  explicit EmitterFronts(const Scene& scene) {
    for (const Emitter& e : scene.emitters) {
      Front f{&e, e.vertices[0], (e.vertices[1] - e.vertices[0]).normalized(), Vec3::Zero(), {}};
      f.v = e.normal.cross(f.u);
      f.outline.resize(size_t(e.loops()));  // the outer loop, then the holes
      for (size_t k = 0; k < e.vertices.size(); ++k)
        f.outline[size_t(e.loop_of(int(k)))].push_back(f.to2(e.vertices[k]));
      fronts_.push_back(std::move(f));
    }
  }
  // Radiance of the first emitter front face hit before distance `tmax`, or zero.
  RGB seen(const Vec3& origin, const Vec3& dir, double tmax) const {
    RGB best = RGB::Zero();
    for (const Front& f : fronts_) {
      const Emitter& e = *f.emitter;
      const double denom = e.normal.dot(dir);
      if (denom >= 0) continue;  // back side or parallel: emitters emit on their front only
      const double t = (e.offset - e.normal.dot(origin)) / denom;
      if (!(t > 0 && t < tmax)) continue;
      // The emitter may be non-convex: the exact crossing-number test in its plane.
      if (point_in_loops(f.outline, f.to2(origin + t * dir)) == PolygonSide::Inside) {
        best = e.radiance;
        tmax = t;
      }
    }
    return best;
  }

 private:
  struct Front {
    const Emitter* emitter;
    Vec3 origin, u, v;
    std::vector<std::vector<Vec2>> outline;
    Vec2 to2(const Vec3& x) const { return {(x - origin).dot(u), (x - origin).dot(v)}; }
  };
  std::vector<Front> fronts_;
};

uint64_t mix_region(uint64_t a, uint64_t b) {
  return (a ^ (b + 0x9e3779b97f4a7c15ULL + (a << 6) + (a >> 2))) * 0x100000001b3ULL;
}

// Regions of samples that see no receiver: they are constant over any pixel they fill.
constexpr uint64_t kRegionMiss = 0x51ed27a1ULL, kRegionBack = 0x7f4a7c15ULL, kRegionEmitter = 0x2545f491ULL;

struct Sample {
  Vec2 pos;  // image coordinates
  RGB value;
  uint64_t region;
};

// Of a sample that reaches the estimator: the receiver's reflectance and side (polygon and
// which face), with which its estimate becomes the sample's value and region.
struct Receiving {
  RGB rho;
  uint64_t side;
};

// Whether the estimator tells regions of smooth irradiance apart (the exact methods); without
// an estimator ("primary"), the receiver polygon is the region.
bool estimator_regions(const IrradianceEstimator* e) {
  if (!e) return true;
  return e->exact();
}

// Least-squares plane through kAdaptiveStart samples' values (s(0) .. s(3)) over their
// positions, per channel, by the normal equations (the 4 points lie one per quarter of their
// cell: well conditioned); false when the positions are (nearly) collinear.
template <class At>
bool fit_plane(At&& s, Eigen::Matrix<double, 3, 3>& coef) {
  Eigen::Matrix<double, kAdaptiveStart, 3> a, b;
  const Vec2 c = s(0).pos;
  for (int i = 0; i < kAdaptiveStart; ++i) {
    a.row(i) << 1.0, s(i).pos.x() - c.x(), s(i).pos.y() - c.y();
    b.row(i) = s(i).value.matrix().transpose();
  }
  const Eigen::Matrix3d ata = a.transpose() * a;
  const double scale = a.rightCols<2>().cwiseAbs().maxCoeff();
  if (!(ata.determinant() > 1e-9 * std::pow(scale, 4) * kAdaptiveStart)) return false;
  coef = ata.ldlt().solve(a.transpose() * b);
  return true;
}

}  // namespace

std::vector<bool> emitter_pixel_mask(const Scene& scene, const Camera& cam, int width, int height, int grow) {
  const PinholeCamera camera(cam, width, height);
  std::vector<bool> mask(size_t(width) * size_t(height), false);
  const double near = 1e-9 * std::max(1e-300, scene.bounds().extent());
  for (const Emitter& e : scene.emitters) {
    const std::vector<Vec3> front =
        clip_polygon_to_halfspace(e.outer(), camera.forward(), camera.forward().dot(camera.eye()) + near);
    if (front.empty()) continue;
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (const Vec3& v : front) {
      Vec2 r;
      if (!camera.project(v, r)) continue;
      lo[0] = std::min(lo[0], r.x()), hi[0] = std::max(hi[0], r.x());
      lo[1] = std::min(lo[1], r.y()), hi[1] = std::max(hi[1], r.y());
    }
    if (!(lo[0] <= hi[0])) continue;
    const auto clampi = [](double v, int n) { return int(std::clamp(v, -1.0, double(n))); };
    const int x0 = std::max(0, clampi(std::floor(lo[0]), width) - grow),
              x1 = std::min(width - 1, clampi(std::floor(hi[0]), width) + grow);
    const int y0 = std::max(0, clampi(std::floor(lo[1]), height) - grow),
              y1 = std::min(height - 1, clampi(std::floor(hi[1]), height) + grow);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) mask[size_t(y) * width + x] = true;
  }
  return mask;
}

namespace {

// The pixels render() samples. The crop window (pbrt's cropwindow) is pixels (ox, oy) ..
// (ox + W, oy + H) of the full frame; sample positions are keyed by full-frame pixel, so a crop
// equals that part of the full image. Pixels (-reach .. W + reach) are sampled (the filter's
// band), and adaptive pass 1 also a ring of one more pixel.
struct SampledWindow {
  int ox = 0, oy = 0, W = 0, H = 0, reach = 0, ring = 0;
  int rows = 0, cols = 0;  // sampled pixels, from (-reach, -reach)
};

SampledWindow sampled_window(const RenderOptions& o) {
  if (o.width <= 0 || o.height <= 0) throw InputError("render: width and height must be positive");
  SampledWindow w;
  const bool cropped = o.crop.width != 0 || o.crop.height != 0;
  w.ox = cropped ? o.crop.x : 0, w.oy = cropped ? o.crop.y : 0;
  w.W = cropped ? o.crop.width : o.width, w.H = cropped ? o.crop.height : o.height;
  if (cropped && (w.ox < 0 || w.oy < 0 || w.W <= 0 || w.H <= 0 || w.ox + w.W > o.width || w.oy + w.H > o.height))
    throw InputError("render: crop window " + std::to_string(w.W) + "x" + std::to_string(w.H) + " at " +
                     std::to_string(w.ox) + "," + std::to_string(w.oy) + " is not inside the " +
                     std::to_string(o.width) + "x" + std::to_string(o.height) + " image");
  w.reach = o.filter.reach();
  w.ring = w.reach + 1;
  w.rows = w.H + 2 * w.reach, w.cols = w.W + 2 * w.reach;
  return w;
}

PinholeCamera render_camera(const Scene& scene, const RenderOptions& o) {
  const Camera* cam = o.camera.empty() ? &scene.cameras.front() : scene.camera(o.camera);
  if (!cam) throw InputError(scene.source + ": no camera named '" + o.camera + "'");
  return PinholeCamera(*cam, o.width, o.height);
}

// Sample i of sampled pixel (px, py), whose scrambles are `key` (sampler.key of its full-frame
// pixel): its position in window coordinates and its camera ray.
Ray primary_ray(const PinholeCamera& camera, const PixelSampler& sampler, const SampledWindow& w, int px, int py,
                const PixelSampler::PixelKey& key, int i, Vec2& pos) {
  const Vec2 off = sampler.position(key, i);
  pos = Vec2(px + off.x(), py + off.y());
  return camera.ray(pos.x() + w.ox, pos.y() + w.oy);
}

}  // namespace

bool PrimaryHits::matches(const RenderOptions& o) const {
  return !samples_.empty() && o.width == key_.width && o.height == key_.height && o.spp == key_.spp &&
         o.seed == key_.seed && o.camera == key_.camera && o.filter.reach() == key_.filter.reach() &&
         o.crop.x == key_.crop.x && o.crop.y == key_.crop.y && o.crop.width == key_.crop.width &&
         o.crop.height == key_.crop.height;
}

PrimaryHits trace_primary_hits(const Scene& scene, const RayTracer& tracer, const RenderOptions& o) {
  const SampledWindow w = sampled_window(o);
  const PinholeCamera camera = render_camera(scene, o);
  const PixelSampler sampler(o.spp, o.seed);
  PrimaryHits g;
  g.key_ = o;
  g.ring_ = w.ring, g.n_ = sampler.count();
  g.rows_ = w.H + 2 * w.ring, g.cols_ = w.W + 2 * w.ring;
  g.samples_.resize(size_t(g.rows_) * size_t(g.cols_) * size_t(g.n_));
  tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(-w.ring, w.H + w.ring, 1), [&](const tbb::blocked_range<int>& range) {
      for (int py = range.begin(); py < range.end(); ++py)
        for (int px = -w.ring; px < w.W + w.ring; ++px) {
          const PixelSampler::PixelKey key = sampler.key(px + w.ox, py + w.oy);
          for (int i = 0; i < g.n_; ++i) {
            PrimaryHits::Sample& q = g.samples_[g.index(px, py, i)];
            const Ray ray = primary_ray(camera, sampler, w, px, py, key, i, q.pos);
            const Hit hit = tracer.intersect(ray.origin, ray.dir, 0.0, INFINITY);
            q.dir = ray.dir;
            q.t = hit.hit ? hit.t : INFINITY;
            q.polygon = hit.hit ? hit.polygon : -1;
          }
        }
    });
  });
  return g;
}

Image render(const Scene& scene, const RayTracer& tracer, const IrradianceEstimator* estimator, const RenderOptions& o,
             RenderStats* stats, const PrimaryHits* hits) {
  const SampledWindow win = sampled_window(o);
  const PinholeCamera camera = render_camera(scene, o);
  if (hits && !hits->matches(o)) throw std::logic_error("render: the primary hits were traced with other options");
  const int ox = win.ox, oy = win.oy, W = win.W, H = win.H;
  const PixelSampler sampler(o.spp, o.seed);
  const PixelFilter& filter = o.filter;
  const int n = sampler.count(), reach = win.reach, span = 2 * reach + 1;
  const int rows = win.rows, cols = win.cols;
  const int start = std::min(n, kAdaptiveStart);
  // A box of radius >= 1/2 weighs every sample of its own pixel 1 (and reaches no other).
  const bool unit_weights = reach == 0 && filter.kind == PixelFilter::Kind::Box && filter.radius >= 0.5;
  const size_t emitters = scene.emitters.size();
  Image image(W, H);
  // With a filter wider than a pixel, samples of one row reach 2 reach + 1 image rows: each
  // sampled row accumulates into its own band (float: memory), summed in a fixed order at the
  // end, so the result does not depend on scheduling.
  std::vector<std::vector<float>> bands(reach > 0 ? size_t(rows) : 0);
  struct Local {
    long primary = 0, hits = 0, samples = 0, refined = 0;
    EstimatorCounters c;
    std::vector<Sample> samples_buf;
    std::vector<uint8_t> taken;  // per sample of the pixel being refined: shaded or set
    std::vector<Vec2> light_uv;
    std::vector<double> acc;  // span x span targets x (r, g, b, weight) for one sampled pixel
    // A run of samples shaded together (shade_run): its samples, and of those that reach the
    // estimator, the shading points, their finishing data, estimates and places in the run.
    std::vector<Sample> run;
    std::vector<ShadingPoint> points;
    std::vector<Receiving> receiving;
    std::vector<SampleEstimate> estimates;
    std::vector<int> slot;
  };
  tbb::enumerable_thread_specific<Local> locals;
  const EmitterFronts fronts(scene);
  Progress progress("render", rows, o.progress);

  // One pixel sample i of sampled pixel (px, py), whose scrambles are `key` (read only when the
  // primary ray is traced), up to the estimator: its position, and its value and region where
  // the ray sees no receiving side (nothing, an emitter, the back of a one-sided polygon) or
  // there is no estimator ("primary"); otherwise false, with the shading point and what the
  // estimate is finished with (finish).
  auto begin = [&](Local& local, int px, int py, const PixelSampler::PixelKey& key, int i, Sample& out,
                   ShadingPoint& sp, Receiving& rec) -> bool {
    out = {Vec2::Zero(), RGB::Zero(), kRegionMiss};
    ++local.samples;
    Ray ray;
    Hit hit;
    if (hits) {  // the cached primary hit (render/renderer.h PrimaryHits)
      const PrimaryHits::Sample& q = hits->at(px, py, i);
      out.pos = q.pos;
      ray = {camera.eye(), q.dir};
      hit.polygon = q.polygon;
      hit.hit = q.polygon >= 0;
      if (hit.hit) hit.t = q.t, hit.point = ray.origin + q.t * ray.dir;
    } else {
      ray = primary_ray(camera, sampler, win, px, py, key, i, out.pos);
      ++local.primary;
      hit = tracer.intersect(ray.origin, ray.dir, 0.0, INFINITY);
    }
    const RGB light = fronts.seen(ray.origin, ray.dir, hit.hit ? hit.t : INFINITY);
    if ((light > 0).any()) {
      out.value = o.quantity == Quantity::Radiance ? light : RGB::Zero();
      out.region = mix_region(kRegionEmitter, uint64_t(light.sum() * 1e6));
      return false;
    }
    if (!hit.hit) return false;
    ++local.hits;
    if (!shading_point_from_hit(scene, hit.polygon, hit.point, ray.dir, sp)) {
      out.region = mix_region(kRegionBack, uint64_t(hit.polygon));
      return false;
    }
    rec.side = uint64_t(hit.polygon) * 2 + (sp.n.dot(scene.polygons[hit.polygon].normal) < 0);
    rec.rho = scene.objects[scene.polygons[hit.polygon].object].reflectance;
    if (!estimator) {  // "primary": the floor every renderer pays, shaded by reflectance
      out.value = rec.rho * std::abs(sp.n.dot(ray.dir));
      out.region = rec.side;
      return false;
    }
    return true;
  };
  const auto finish = [&](const SampleEstimate& se, const Receiving& rec, Sample& out) {
    out.value = o.quantity == Quantity::Radiance ? RGB(rec.rho * se.estimate.value / M_PI) : se.estimate.value;
    out.region = se.region == kNoRegion ? kNoRegion : mix_region(se.region, rec.side);
  };
  auto shade = [&](Local& local, int px, int py, const PixelSampler::PixelKey& key, int i) -> Sample {
    Sample out;
    ShadingPoint sp;
    Receiving rec;
    if (!begin(local, px, py, key, i, out, sp, rec)) return out;
    // The light sample of each emitter (exact methods do not take one).
    local.light_uv.resize(emitters);
    if (!estimator->exact())
      for (size_t k = 0; k < emitters; ++k) local.light_uv[k] = sampler.light(px + ox, py + oy, i, int(k));
    // A stream per (pixel, sample) for estimators that draw their own numbers.
    Pcg32 rng(o.seed,
              (uint64_t(uint32_t(py + oy + reach)) << 40 ^ uint64_t(uint32_t(px + ox + reach)) << 20) * uint64_t(n) +
                  uint64_t(i));
    finish(estimator->estimate_sample(sp, PixelSample{local.light_uv}, rng, local.c), rec, out);
    return out;
  };
  // Samples [0, m) of sampled pixels [px0, px1) of row py into local.run (pixel by pixel): as
  // shade() of each, but an exact estimator gets all of their shading points in one call
  // (IrradianceEstimator::estimate_points, whose values do not depend on the batch).
  const bool batch = estimator && estimator->exact();
  const auto shade_run = [&](Local& local, int py, int px0, int px1, int m) {
    local.run.resize(size_t(px1 - px0) * size_t(m));
    if (!batch) {
      for (int px = px0; px < px1; ++px) {
        const PixelSampler::PixelKey key = sampler.key(px + ox, py + oy);
        for (int i = 0; i < m; ++i) local.run[size_t(px - px0) * m + i] = shade(local, px, py, key, i);
      }
      return;
    }
    local.points.clear(), local.receiving.clear(), local.slot.clear();
    for (int px = px0; px < px1; ++px) {
      const PixelSampler::PixelKey key = hits ? PixelSampler::PixelKey{} : sampler.key(px + ox, py + oy);
      for (int i = 0; i < m; ++i) {
        const int q = (px - px0) * m + i;
        ShadingPoint& sp = local.points.emplace_back();
        Receiving rec;
        if (!begin(local, px, py, key, i, local.run[size_t(q)], sp, rec)) {
          local.points.pop_back();
          continue;
        }
        local.receiving.push_back(rec), local.slot.push_back(q);
      }
    }
    local.estimates.resize(local.points.size());
    estimator->estimate_points(local.points, local.estimates, local.c);
    for (size_t k = 0; k < local.points.size(); ++k)
      finish(local.estimates[k], local.receiving[k], local.run[size_t(local.slot[k])]);
  };
  // Pixels per run: about 64 samples.
  const auto run_pixels = [&](int m) { return std::max(1, 64 / m); };

  // Adaptive sampling, pass 1: the first `start` samples of every sampled pixel and of a ring of
  // pixels around them (so that a crop decides as the full image does), kept (values as float:
  // memory) so that pass 2 can compare a pixel's regions with its neighbours'. An edge passing
  // near a pixel's border can slip between its own first samples, but then it separates them
  // from the neighbour's across that border.
  const bool adaptive = o.adaptive && estimator_regions(estimator) && start < n;
  struct FirstSample {
    Eigen::Array3f value;
    uint64_t region;
  };
  const int ring = win.ring;
  std::vector<FirstSample> first(adaptive ? size_t(rows + 2) * size_t(cols + 2) * start : 0);
  const auto first_of = [&](int px, int py) {
    return &first[(size_t(py + ring) * size_t(cols + 2) + size_t(px + ring)) * start];
  };
  const auto t0 = std::chrono::steady_clock::now();
  tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    if (adaptive)
      tbb::parallel_for(tbb::blocked_range<int>(0, rows + 2, 1), [&](const tbb::blocked_range<int>& range) {
        Local& local = locals.local();
        for (int r = range.begin(); r < range.end(); ++r)
          for (int px0 = -ring; px0 < W + ring; px0 += run_pixels(start)) {
            const int px1 = std::min(W + ring, px0 + run_pixels(start));
            shade_run(local, r - ring, px0, px1, start);
            for (int px = px0; px < px1; ++px) {
              FirstSample* f = first_of(px, r - ring);
              for (int i = 0; i < start; ++i) {
                const Sample& q = local.run[size_t(px - px0) * start + i];
                f[i] = {q.value.cast<float>(), q.region};
              }
            }
          }
      });
    // Pass 2: decide, complete, splat. A pixel is smooth when its first samples and those of
    // its 4 neighbours lie in one region: an edge crossing the pixel separates its own samples,
    // or passes between them and a border it crosses, and then separates them from the
    // neighbour's beyond it.
    const auto smooth = [&](int px, int py) {
      const FirstSample* f = first_of(px, py);
      const uint64_t region = f[0].region;
      if (region == kNoRegion) return false;
      const int nb[5][2] = {{0, 0}, {-1, 0}, {1, 0}, {0, -1}, {0, 1}};
      for (const auto& d : nb) {
        const FirstSample* g = first_of(px + d[0], py + d[1]);
        for (int i = 0; i < start; ++i)
          if (g[i].region != region) return false;
      }
      return true;
    };
    // A pixel that is not smooth is refined as a quadtree of cells (the sampler's net property:
    // of the first 4^(L+1) points, each cell of side 2^-L holds 4, one per quarter). A cell of
    // level L whose 4 points and the points known in its 4 neighbouring cells (this pixel's,
    // and the neighbours' first samples beyond its border) lie in one region stops: its later points take
    // the plane through its 4. Otherwise it takes the points up to 4^(L+2) and its quarters
    // decide; where 4^(L+2) would exceed spp, it takes all of its points.
    const auto refine = [&](Local& local, int px, int py, const PixelSampler::PixelKey& key) {
      std::vector<Sample>& smp = local.samples_buf;
      std::vector<uint8_t>& taken = local.taken;
      std::fill(taken.begin(), taken.end(), 0);
      std::fill(taken.begin(), taken.begin() + start, 1);
      for (int i = start; i < n; ++i) smp[size_t(i)].pos = Vec2(px, py) + sampler.position(key, i);
      // The neighbours' first samples (positions in this pixel's coordinates, regions).
      std::array<std::pair<Vec2, uint64_t>, 4 * kAdaptiveStart> around;
      int na = 0;
      const int nb[4][2] = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}};
      for (const auto& d : nb) {
        const FirstSample* g = first_of(px + d[0], py + d[1]);
        const PixelSampler::PixelKey k = sampler.key(px + d[0] + ox, py + d[1] + oy);
        for (int i = 0; i < start; ++i) around[size_t(na++)] = {Vec2(d[0], d[1]) + sampler.position(k, i), g[i].region};
      }
      const auto inside = [](const Vec2& q, double x0, double y0, double size, double h) {
        const double x = q.x() - x0, y = q.y() - y0;
        return (x >= -h && x < size + h && y >= 0 && y < size) || (x >= 0 && x < size && y >= -h && y < size + h);
      };
      const auto cell = [&](auto& self, int level, int cx, int cy, int count) -> void {
        const double size = std::ldexp(1.0, -level), x0 = cx * size, y0 = cy * size;
        const auto in_cell = [&](int i) { return inside(smp[size_t(i)].pos - Vec2(px, py), x0, y0, size, 0.0); };
        std::array<int, kAdaptiveStart> own;
        int m = 0;
        for (int i = 0; i < count && m <= kAdaptiveStart; ++i)
          if (in_cell(i)) (m < kAdaptiveStart ? own[size_t(m)] = i : 0), ++m;
        // (The pixel itself, level 0, was found not smooth already.)
        bool smooth_cell = level > 0 && m == kAdaptiveStart && smp[size_t(own[0])].region != kNoRegion;
        for (int k = 1; k < m && smooth_cell; ++k)
          smooth_cell = smp[size_t(own[size_t(k)])].region == smp[size_t(own[0])].region;
        const uint64_t region = m ? smp[size_t(own[0])].region : kNoRegion;
        for (int i = 0; i < n && smooth_cell; ++i)
          if (taken[size_t(i)] && inside(smp[size_t(i)].pos - Vec2(px, py), x0, y0, size, size))
            smooth_cell = smp[size_t(i)].region == region;
        for (int k = 0; k < na && smooth_cell; ++k)
          if (inside(around[size_t(k)].first, x0, y0, size, size)) smooth_cell = around[size_t(k)].second == region;
        Eigen::Matrix<double, 3, 3> coef;
        if (smooth_cell && fit_plane([&](int k) -> const Sample& { return smp[size_t(own[size_t(k)])]; }, coef)) {
          const Vec2 c = smp[size_t(own[0])].pos;
          for (int i = count; i < n; ++i)
            if (in_cell(i)) {
              const Vec2 d = smp[size_t(i)].pos - c;
              smp[size_t(i)].value = (Eigen::RowVector3d(1.0, d.x(), d.y()) * coef).transpose().array();
              smp[size_t(i)].region = region, taken[size_t(i)] = 2;
            }
          return;
        }
        const int next = 4 * count <= n ? 4 * count : n;
        for (int i = count; i < next; ++i)
          if (in_cell(i)) {
            const Vec2 pos = smp[size_t(i)].pos;
            smp[size_t(i)] = shade(local, px, py, key, i);
            smp[size_t(i)].pos = pos;
            taken[size_t(i)] = 1;
          }
        if (next < n)
          for (int q = 0; q < 4; ++q) self(self, level + 1, 2 * cx + (q & 1), 2 * cy + (q >> 1), next);
      };
      cell(cell, 0, 0, 0, start);
    };
    tbb::parallel_for(tbb::blocked_range<int>(0, rows, 1), [&](const tbb::blocked_range<int>& range) {
      Local& local = locals.local();
      local.samples_buf.resize(size_t(n));
      local.taken.resize(size_t(n));
      local.acc.resize(size_t(span) * span * 4);
      for (int r = range.begin(); r < range.end(); ++r) {
        const int py = r - reach;
        if (reach > 0) bands[size_t(r)].assign(size_t(span) * W * 4, 0.0f);
        if (!adaptive && unit_weights) {
          // Every sample weighs 1 in its own pixel only: the pixel is the mean of its samples,
          // summed in order from 0 as the splat below sums them (the same bits).
          for (int px0 = 0; px0 < W; px0 += run_pixels(n)) {
            const int px1 = std::min(W, px0 + run_pixels(n));
            shade_run(local, py, px0, px1, n);
            for (int px = px0; px < px1; ++px) {
              RGB sum = RGB::Zero();
              for (int i = 0; i < n; ++i) sum += local.run[size_t(px - px0) * n + i].value;
              image.at(px, py) = RGB(sum[0], sum[1], sum[2]) / double(n);
            }
          }
          progress.advance();
          continue;
        }
        int run_begin = -reach, run_end = -reach;  // without adaptive sampling: the run holding px
        for (int px = -reach; px < W + reach; ++px) {
          std::vector<Sample>& smp = local.samples_buf;
          const PixelSampler::PixelKey key = sampler.key(px + ox, py + oy);
          int have = 0;
          if (adaptive) {
            const FirstSample* f = first_of(px, py);
            for (; have < start; ++have)
              smp[size_t(have)] = {Vec2(px, py) + sampler.position(key, have), f[have].value.cast<double>(),
                                   f[have].region};
          }
          std::fill(local.acc.begin(), local.acc.end(), 0.0);
          // Splat (pbrt-v3 Film::AddSample) samples [0, m), first in double for this pixel.
          const auto splat = [&](int m) {
            for (int i = 0; i < m; ++i) {
              const Sample& q = smp[size_t(i)];
              for (int dy = -reach; dy <= reach; ++dy)
                for (int dx = -reach; dx <= reach; ++dx) {
                  const double w = filter.weight(q.pos.x() - (px + dx + 0.5), q.pos.y() - (py + dy + 0.5));
                  if (w <= 0) continue;
                  double* a = &local.acc[(size_t(dy + reach) * span + size_t(dx + reach)) * 4];
                  a[0] += w * q.value[0], a[1] += w * q.value[1], a[2] += w * q.value[2], a[3] += w;
                }
            }
          };
          Eigen::Matrix<double, 3, 3> coef;
          if (adaptive && smooth(px, py) && fit_plane([&](int i) -> const Sample& { return smp[size_t(i)]; }, coef)) {
            // One smooth region: the remaining samples' values from the plane through the first,
            // splatted through the filter's moments sum w (1, x, y) of their positions (the
            // plane is linear: the same sums as splatting each value).
            splat(start);
            const Vec2 c = smp[0].pos;
            for (int dy = -reach; dy <= reach; ++dy)
              for (int dx = -reach; dx <= reach; ++dx) {
                Eigen::RowVector3d m = Eigen::RowVector3d::Zero();
                const Vec2 centre(px + dx + 0.5, py + dy + 0.5);
                for (int i = start; i < n; ++i) {
                  const Vec2 pos = Vec2(px, py) + sampler.position(key, i);
                  const double w = unit_weights ? 1.0 : filter.weight(pos.x() - centre.x(), pos.y() - centre.y());
                  if (w > 0) m += w * Eigen::RowVector3d(1.0, pos.x() - c.x(), pos.y() - c.y());
                }
                const Eigen::RowVector3d v = m * coef;
                double* a = &local.acc[(size_t(dy + reach) * span + size_t(dx + reach)) * 4];
                a[0] += v[0], a[1] += v[1], a[2] += v[2], a[3] += m[0];
              }
          } else if (adaptive) {
            refine(local, px, py, key);
            ++local.refined;
            splat(n);
          } else {
            if (px == run_end) {
              run_begin = px, run_end = std::min(W + reach, px + run_pixels(n));
              shade_run(local, py, run_begin, run_end, n);
            }
            std::copy_n(local.run.begin() + long(px - run_begin) * n, n, smp.begin());
            splat(n);
          }
          if (reach == 0) {
            if (local.acc[3] > 0) image.at(px, py) = RGB(local.acc[0], local.acc[1], local.acc[2]) / local.acc[3];
            continue;
          }
          for (int dy = -reach; dy <= reach; ++dy)
            for (int dx = -reach; dx <= reach; ++dx) {
              const int tx = px + dx, ty = py + dy;
              if (tx < 0 || tx >= W || ty < 0 || ty >= H) continue;
              const double* a = &local.acc[(size_t(dy + reach) * span + size_t(dx + reach)) * 4];
              float* b = &bands[size_t(r)][(size_t(dy + reach) * W + size_t(tx)) * 4];
              for (int ch = 0; ch < 4; ++ch) b[ch] += float(a[ch]);
            }
        }
        progress.advance();
      }
    });
    if (reach > 0) {
      // Image row y receives from sampled rows y - reach .. y + reach, band offset reach - d.
      tbb::parallel_for(0, H, [&](int y) {
        for (int x = 0; x < W; ++x) {
          double a[4] = {0, 0, 0, 0};
          for (int d = -reach; d <= reach; ++d) {
            const int r = y + d + reach;  // sampled row y + d
            if (r < 0 || r >= rows) continue;
            const float* b = &bands[size_t(r)][(size_t(reach - d) * W + size_t(x)) * 4];
            for (int ch = 0; ch < 4; ++ch) a[ch] += b[ch];
          }
          if (a[3] > 0) image.at(x, y) = RGB(a[0], a[1], a[2]) / a[3];
        }
      });
    }
  });
  progress.finish();
  if (stats) {
    stats->render_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    stats->pixels_sampled = long(rows) * long(cols);
    for (const Local& l : locals) {
      stats->primary_rays += l.primary;
      stats->hits += l.hits;
      stats->samples += l.samples;
      stats->pixels_refined += l.refined;
      stats->counters.points += l.c.points;
      stats->counters.shadow_rays += l.c.shadow_rays;
      stats->counters.blockers_tested += l.c.blockers_tested;
    }
  }
  return image;
}

}  // namespace penumbra
