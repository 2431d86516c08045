#include "render/interp_estimator.h"

namespace penumbra {
namespace {

class InterpEstimator final : public IrradianceEstimator {
 public:
  explicit InterpEstimator(const InterpolantSet& set) : set_(set) {}
  std::string name() const override { return "interp"; }
  bool exact() const override { return false; }
  Estimate estimate(const ShadingPoint& x, Pcg32&, EstimatorCounters& counters) const override {
    ++counters.points;
    Estimate est;
    // Interpolants live on receiver polygons; a free point has none.
    if (x.polygon >= 0) est.value = set_.irradiance(x.polygon, x.p, x.n);
    return est;
  }

 private:
  const InterpolantSet& set_;
};

}  // namespace

std::unique_ptr<IrradianceEstimator> make_interp_estimator(const InterpolantSet& set) {
  return std::make_unique<InterpEstimator>(set);
}

std::unique_ptr<IrradianceEstimator> InterpForRendering::build(const Scene& scene, const RayTracer& tracer,
                                                               BpMethod method, const InterpolantOptions& options) {
  mesh.build(scene, tracer, method, options.threads);
  interpolants = InterpolantSet::build(mesh.dm, mesh.bps, options, &stats);
  return make_interp_estimator(interpolants);
}

}  // namespace penumbra
