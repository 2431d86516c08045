// Stratified Monte Carlo estimate of direct irradiance from area emitters with shadow rays —
// what users otherwise use, and the noisy reference penumbra's exact methods are compared to.
#pragma once
#include <array>
#include <vector>

#include "render/estimator.h"

namespace penumbra {

// Uniform area sampling of a (possibly non-convex) emitter polygon: triangles chosen by an
// area CDF, then the square-root map, so stratified (u, v) stay stratified on the polygon.
class EmitterSampler {
 public:
  explicit EmitterSampler(const Emitter& emitter);
  Vec3 sample(double u, double v) const;
  double area() const { return area_; }

 private:
  std::vector<std::array<Vec3, 3>> triangles_;
  std::vector<double> cdf_;
  double area_ = 0;
};

class MonteCarloEstimator final : public IrradianceEstimator {
 public:
  MonteCarloEstimator(const Scene& scene, const RayTracer& tracer, int spp);
  std::string name() const override { return "mc"; }
  bool exact() const override { return false; }
  // spp samples per emitter in a jittered sqrt(spp) x sqrt(spp) grid (spp rounded down to a
  // multiple of the replicate count). The standard error comes from kReplicates independent
  // stratified sub-estimates, so it is honest for the stratified estimator.
  Estimate estimate(const ShadingPoint& x, Pcg32& rng, EstimatorCounters& counters) const override;
  // One pixel sample (render/renderer): one light sample per emitter at sample.light_uv[k],
  // stratified with the pixel position; the pixel's mean over its samples is the estimate.
  SampleEstimate estimate_sample(const ShadingPoint& x, const PixelSample& sample, Pcg32& rng,
                                 EstimatorCounters& counters) const override;
  static constexpr int kReplicates = 4;

 private:
  const Scene& scene_;
  const RayTracer& tracer_;
  int spp_;
  double ray_eps_;
  std::vector<EmitterSampler> samplers_;
  // Eq. 1's integrand for the light point (u, v) of emitter k, divided by its density: A cos cos / r^2
  // (0 when facing away or occluded).
  double sample_emitter(size_t k, const Vec3& origin, const Vec3& n, double u, double v,
                        EstimatorCounters& counters) const;
};

}  // namespace penumbra
