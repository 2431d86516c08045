#include "render/mc.h"

#include <algorithm>
#include <cmath>

#include "accel/ray_tracer.h"
#include "geometry/polygon.h"
#include "util/random.h"

namespace penumbra {

EmitterSampler::EmitterSampler(const Emitter& e) {
  for (const auto& t : triangulate_polygon_with_holes(e.vertices, e.hole_begin, e.normal)) {
    const std::array<Vec3, 3> tri{e.vertices[t[0]], e.vertices[t[1]], e.vertices[t[2]]};
    const double a = 0.5 * (tri[1] - tri[0]).cross(tri[2] - tri[0]).norm();
    if (a <= 0) continue;
    triangles_.push_back(tri);
    area_ += a;
    cdf_.push_back(area_);
  }
}

Vec3 EmitterSampler::sample(double u, double v) const {
  // Pick the triangle with u, then reuse the remainder of u so stratification carries over.
  const double target = u * area_;
  size_t i = std::upper_bound(cdf_.begin(), cdf_.end(), target) - cdf_.begin();
  i = std::min(i, cdf_.size() - 1);
  const double lo = i ? cdf_[i - 1] : 0.0;
  const double uu = std::clamp((target - lo) / (cdf_[i] - lo), 0.0, 1.0);
  const double su = std::sqrt(uu);
  const auto& t = triangles_[i];
  return (1 - su) * t[0] + su * (1 - v) * t[1] + su * v * t[2];
}

MonteCarloEstimator::MonteCarloEstimator(const Scene& scene, const RayTracer& tracer, int spp)
    : scene_(scene), tracer_(tracer), spp_(std::max(1, spp)) {
  ray_eps_ = 1e-7 * std::max(1e-12, scene.bounds().extent());
  for (const Emitter& e : scene.emitters) samplers_.emplace_back(e);
}

double MonteCarloEstimator::sample_emitter(size_t k, const Vec3& origin, const Vec3& n, double u, double v,
                                           EstimatorCounters& counters) const {
  const EmitterSampler& s = samplers_[k];
  const Vec3 d = s.sample(u, v) - origin;
  const double r2 = d.squaredNorm();
  const double cos_r = n.dot(d), cos_e = -scene_.emitters[k].normal.dot(d);
  if (cos_r <= 0 || cos_e <= 0 || r2 <= 0) return 0;
  ++counters.shadow_rays;
  if (tracer_.occluded(origin, d, 0.0, 1.0 - 1e-9)) return 0;
  return s.area() * cos_r * cos_e / (r2 * r2);
}

SampleEstimate MonteCarloEstimator::estimate_sample(const ShadingPoint& x, const PixelSample& sample, Pcg32&,
                                                    EstimatorCounters& counters) const {
  SampleEstimate out;
  ++counters.points;
  const Vec3 origin = x.p + ray_eps_ * x.n;
  for (size_t k = 0; k < scene_.emitters.size() && k < sample.light_uv.size(); ++k) {
    if (samplers_[k].area() <= 0) continue;
    const Vec2& uv = sample.light_uv[k];
    out.estimate.value += scene_.emitters[k].radiance * sample_emitter(k, origin, x.n, uv.x(), uv.y(), counters);
  }
  return out;
}

Estimate MonteCarloEstimator::estimate(const ShadingPoint& x, Pcg32& rng, EstimatorCounters& counters) const {
  // Replicates: independent stratified sub-estimates whose spread gives an honest standard
  // error (the per-sample variance would overstate the error of a stratified estimate).
  const int replicates = std::clamp(spp_ / 16, 1, 64);
  const int per = std::max(1, spp_ / replicates);
  const int gx = std::max(1, int(std::floor(std::sqrt(double(per))))), gy = std::max(1, per / gx);
  const int n = gx * gy;
  const Vec3 origin = x.p + ray_eps_ * x.n;
  Estimate est;
  ++counters.points;
  for (size_t k = 0; k < scene_.emitters.size(); ++k) {
    const Emitter& e = scene_.emitters[k];
    const EmitterSampler& s = samplers_[k];
    if (s.area() <= 0) continue;
    double sum = 0, sum_sq = 0;  // over replicate means (or samples when replicates == 1)
    for (int r = 0; r < replicates; ++r) {
      double rsum = 0;
      for (int j = 0; j < n; ++j) {
        const double u = ((j % gx) + rng.uniform()) / gx, v = ((j / gx) + rng.uniform()) / gy;
        const double f = sample_emitter(k, origin, x.n, u, v, counters);
        rsum += f;
        if (replicates == 1) sum_sq += f * f;
      }
      if (replicates == 1) {
        sum = rsum;
      } else {
        sum += rsum / n;
        sum_sq += (rsum / n) * (rsum / n);
      }
    }
    double mean, se;
    if (replicates == 1) {
      mean = sum / n;
      se = n > 1 ? std::sqrt(std::max(0.0, (sum_sq / n - mean * mean) / (n - 1))) : 0.0;
    } else {
      mean = sum / replicates;
      se = std::sqrt(std::max(0.0, (sum_sq / replicates - mean * mean) / (replicates - 1)));
    }
    est.value += e.radiance * mean;
    est.stderr_ += (e.radiance * se).square();  // variances add: emitters sampled independently
  }
  est.stderr_ = est.stderr_.sqrt();
  return est;
}

}  // namespace penumbra
