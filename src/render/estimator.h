// Direct irradiance at a shading point, behind one interface so every renderer and the
// `irradiance` command share the pixel loop: the exact explicit backprojection
// (paper §2/§4), stratified Monte Carlo, and later the mesh's stored backprojections (§5.1).
#pragma once
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string>

#include "geometry/vec.h"
#include "scene/scene.h"

namespace penumbra {

class RayTracer;
class Pcg32;

// A point that receives light: position, unit normal of the receiving side, and the polygon it
// lies on (-1 for a free point, as in `penumbra irradiance`).
struct ShadingPoint {
  Vec3 p;
  Vec3 n;
  PolygonId polygon = -1;
};

struct Estimate {
  RGB value = RGB::Zero();    // irradiance E, summed over emitters
  RGB stderr_ = RGB::Zero();  // standard error (0 for exact methods)
};

// Per-thread counters, summed by the caller.
struct EstimatorCounters {
  long points = 0;
  long shadow_rays = 0;
  long blockers_tested = 0;
};

// What the pixel loop (render/renderer) hands an estimator with one sample of a pixel: for each
// emitter k, light_uv[k] in [0, 1)^2, drawn jointly with the sample's position in the pixel
// (render/pixel_sampler), so a method taking one light sample per pixel sample is stratified
// over pixel and light together.
struct PixelSample {
  std::span<const Vec2> light_uv;
};

// Region of smooth irradiance a point lies in, for adaptive pixel sampling: points of one
// receiver polygon with equal ids lie in one face of the discontinuity mesh (or have the same
// backprojection signature), where irradiance is smooth. kNoRegion: the method cannot tell.
inline constexpr uint64_t kNoRegion = std::numeric_limits<uint64_t>::max();

struct SampleEstimate {
  Estimate estimate;
  uint64_t region = kNoRegion;
};

// One sample of an exact estimator whose shading hashes the region as it goes:
// `shade(uint64_t* region)` mixes its ids into the seeded hash; the result is never kNoRegion.
template <class Shade>
SampleEstimate shade_with_region(Shade&& shade) {
  uint64_t region = 0x9e3779b97f4a7c15ULL;
  SampleEstimate s;
  s.estimate = shade(&region);
  s.region = region == kNoRegion ? region - 1 : region;
  return s;
}

class IrradianceEstimator {
 public:
  virtual ~IrradianceEstimator() = default;
  virtual std::string name() const = 0;
  virtual bool exact() const = 0;
  // `rng` is a per-point stream (deterministic for a seed); exact methods ignore it.
  virtual Estimate estimate(const ShadingPoint& x, Pcg32& rng, EstimatorCounters& counters) const = 0;
  // One pixel sample. The default ignores the light samples and reports no region (so the
  // pixel takes all its samples): estimate() as for a free point.
  virtual SampleEstimate estimate_sample(const ShadingPoint& x, const PixelSample& sample, Pcg32& rng,
                                         EstimatorCounters& counters) const {
    (void)sample;
    return {estimate(x, rng, counters), kNoRegion};
  }
  // Exact methods: the samples of several points at once (a run of a pixel row's samples),
  // out[i] as estimate_sample of points[i] gives it — whatever the other points, so an image
  // does not depend on how its samples are grouped. The mesh method evaluates the points of one
  // mesh face together (Eq. 1 over four points at a time); the default takes them one by one.
  virtual void estimate_points(std::span<const ShadingPoint> points, std::span<SampleEstimate> out,
                               EstimatorCounters& counters) const;
};

// method: "explicit" or "mc" (spp samples per emitter per point).
std::unique_ptr<IrradianceEstimator> make_estimator(const std::string& method, const Scene& scene,
                                                    const RayTracer& tracer, int spp);

}  // namespace penumbra
