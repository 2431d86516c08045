#include "render/estimator.h"

#include "accel/ray_tracer.h"
#include "backprojection/explicit.h"
#include "backprojection/instance.h"
#include "render/mc.h"
#include "scene/error.h"
#include "util/random.h"

#include <functional>

namespace penumbra {
namespace {

// The paper's explicit method (§4): the backprojection instance at the point, found by
// projecting every blocker between the point and the emitter, then Eq. 1 over its polygons.
class ExplicitEstimator final : public IrradianceEstimator {
 public:
  ExplicitEstimator(const Scene& scene, const RayTracer& tracer) : scene_(scene), bp_(scene, tracer) {}
  std::string name() const override { return "explicit"; }
  bool exact() const override { return true; }
  Estimate estimate(const ShadingPoint& x, Pcg32&, EstimatorCounters& counters) const override {
    return shade(x, counters, nullptr);
  }
  // Region: the backprojection signatures of all emitters, hashed (same polygon + same
  // signatures = same combinatorics of the visible part: no discontinuity edge was told apart).
  SampleEstimate estimate_sample(const ShadingPoint& x, const PixelSample&, Pcg32&,
                                 EstimatorCounters& counters) const override {
    return shade_with_region([&](uint64_t* region) { return shade(x, counters, region); });
  }

 private:
  Estimate shade(const ShadingPoint& x, EstimatorCounters& counters, uint64_t* region) const {
    Estimate est;
    ++counters.points;
    for (EmitterId k = 0; k < EmitterId(scene_.emitters.size()); ++k) {
      const Emitter& e = scene_.emitters[k];
      // Points behind or on the emitter plane get nothing (it emits on its front side only):
      // skip the blocker search.
      if (e.normal.dot(x.p) <= e.offset) continue;
      ExplicitBackprojector::Stats st;
      const BackprojectionInstance inst = bp_.compute(k, x.p, &st);
      counters.blockers_tested += st.blockers_tested;
      est.value += irradiance(inst, e, x.p, x.n);
      if (region) *region = (*region ^ (std::hash<std::string>()(inst.signature()) + uint64_t(k))) * 0x100000001b3ULL;
    }
    return est;
  }

  const Scene& scene_;
  ExplicitBackprojector bp_;
};

}  // namespace

void IrradianceEstimator::estimate_points(std::span<const ShadingPoint> points, std::span<SampleEstimate> out,
                                          EstimatorCounters& counters) const {
  Pcg32 rng(0, 0);  // exact methods draw no numbers
  for (size_t i = 0; i < points.size(); ++i) out[i] = estimate_sample(points[i], PixelSample{}, rng, counters);
}

std::unique_ptr<IrradianceEstimator> make_estimator(const std::string& method, const Scene& scene,
                                                    const RayTracer& tracer, int spp) {
  if (method == "explicit") return std::make_unique<ExplicitEstimator>(scene, tracer);
  if (method == "mc") return std::make_unique<MonteCarloEstimator>(scene, tracer, spp);
  throw InputError("unknown method '" + method + "' (expected explicit or mc)");
}

}  // namespace penumbra
