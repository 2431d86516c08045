// The image renderers: a pinhole camera, Embree primary rays, TBB over pixel rows, and an
// IrradianceEstimator per pixel sample. Outgoing radiance of a diffuse receiver is rho*E/pi;
// `Quantity::Irradiance` stores E instead. Samples seeing an emitter's front take its radiance.
//
// Pixels are integrals over their area, as in pbrt: `spp` samples per pixel at stratified
// positions (render/pixel_sampler), each shaded by the method, splatted with the pixel filter
// (pbrt-v3 Film::AddSample: a pixel is the filter-weighted mean of the samples within the
// filter's radius of its centre; pixels beyond the image border are sampled too when the
// filter reaches into the image). Adaptive sampling (exact methods): a pixel first takes
// kAdaptiveStart samples; if they all lie in one region of smooth irradiance (same receiver
// polygon and the same mesh face / backprojection signature: SampleEstimate::region) the pixel
// stops there and its spp sample values are those of the least-squares plane through them
// (so a pixel over which the irradiance is linear gets exactly the full-sampling value);
// otherwise it is refined as a quadtree of cells, each deciding the same way on its own first 4
// points (renderer.cpp), down to taking every sample where the region changes. Deterministic
// for a seed whatever the thread count.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "render/estimator.h"
#include "render/image.h"
#include "render/pixel_sampler.h"

namespace penumbra {

enum class Quantity { Radiance, Irradiance };

// Samples per pixel of the CLI's images by default (`render`, and the image `bake` takes its
// viewer exposure from), as a path tracer's reference would take.
inline constexpr int kImageSpp = 64;

struct RenderOptions {
  std::string method = "explicit";  // explicit | mc | mesh | primary
  int width = 512, height = 512;
  int spp = 1;           // samples per pixel, every method (the CLI's default: kImageSpp)
  PixelFilter filter;    // pbrt's box of radius 0.5 by default
  bool adaptive = true;  // only where the estimator reports regions
  struct Crop {
    int x = 0, y = 0, width = 0, height = 0;
  } crop;              // width 0: the whole image
  std::string camera;  // empty: the scene's first camera
  int threads = 0;     // 0: all cores
  uint64_t seed = 1;
  Quantity quantity = Quantity::Radiance;
  bool progress = false;
};

struct RenderStats {
  double render_s = 0;  // pixel loop only
  long primary_rays = 0;
  long hits = 0;
  long samples = 0;         // pixel samples shaded (primary rays)
  long pixels_sampled = 0;  // image pixels plus the border band the filter reaches
  long pixels_refined = 0;  // adaptive: pixels that took more than their first samples
  EstimatorCounters counters;
  double samples_per_pixel() const { return pixels_sampled ? double(samples) / double(pixels_sampled) : 0.0; }
};

// Samples an adaptive pixel takes before deciding whether to stop.
inline constexpr int kAdaptiveStart = 4;

// The receiving side of a primary hit: the polygon normal facing the ray, or nothing when the
// ray sees the back of a one-sided polygon (which then stays black).
bool shading_point_from_hit(const Scene& scene, PolygonId polygon, const Vec3& p, const Vec3& ray_dir,
                            ShadingPoint& out);

// Pixels of a width x height image from `camera` whose area may meet an emitter's projection
// (its bounding box in the image, after clipping the emitter to the space in front of the eye),
// grown by `grow` pixels: comparisons with other renderers leave them out, since a light seen
// directly is orders brighter than what it lights and its edge pixels dominate any RMSE.
std::vector<bool> emitter_pixel_mask(const Scene& scene, const Camera& camera, int width, int height, int grow);

// The camera's primary hit of every pixel sample render() may take — a G-buffer: the sample's
// position and ray direction, the hit polygon and the distance along the ray (the point is
// eye + t dir, as RayTracer computes it); 56 bytes a sample — so that images of one view under a
// moving light (paper §5.2) re-shade cached hits instead of tracing them. It depends on the
// scene's polygons, not on its emitters, and on the options' camera, size, crop, spp, seed and
// filter reach, which it records.
class PrimaryHits {
 public:
  struct Sample {
    Vec3 dir;           // unit, from the camera's eye
    Vec2 pos;           // in window coordinates (render's splatting)
    double t;           // INFINITY: the ray hits nothing
    PolygonId polygon;  // -1: the ray hits nothing
  };
  PrimaryHits() = default;
  // True when render() with these options reads the same samples.
  bool matches(const RenderOptions& options) const;
  // Sample i of sampled pixel (px, py) of the window (px, py >= -ring).
  const Sample& at(int px, int py, int i) const { return samples_[index(px, py, i)]; }
  size_t size() const { return samples_.size(); }

 private:
  friend PrimaryHits trace_primary_hits(const Scene&, const RayTracer&, const RenderOptions&);
  size_t index(int px, int py, int i) const {
    return (size_t(py + ring_) * size_t(cols_) + size_t(px + ring_)) * size_t(n_) + size_t(i);
  }
  RenderOptions key_;
  int ring_ = 0, cols_ = 0, rows_ = 0, n_ = 0;
  std::vector<Sample> samples_;
};

// Traces every primary ray render(scene, tracer, ., options, .) may shade (in parallel,
// options.threads workers).
PrimaryHits trace_primary_hits(const Scene& scene, const RayTracer& tracer, const RenderOptions& options);

// `hits`, when given, must match `options` (PrimaryHits::matches) and have been traced in a
// scene with the same polygons: primary rays are then read from it instead of traced.
Image render(const Scene& scene, const RayTracer& tracer, const IrradianceEstimator* estimator,
             const RenderOptions& options, RenderStats* stats, const PrimaryHits* hits = nullptr);

}  // namespace penumbra
