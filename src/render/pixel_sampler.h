// Sample positions over a pixel's area and the pixel reconstruction filters (pbrt-v3 §7.8).
//
// Each pixel takes the first N points of a 4-D Sobol' sequence, Owen-scrambled per pixel by
// hashing (Burley 2020, "Practical Hash-based Owen Scrambling"): dimensions 0-1 place the point
// in the pixel, dimensions 2-3 (re-scrambled per emitter) are the light sample a Monte Carlo
// estimator takes with it, so pixel and light are stratified together. Every prefix of 2^m
// points is a (t, m, 4)-net: 4 points fall one per pixel quadrant, 16 one per cell of a 4 × 4
// grid, and so on — adaptive sampling takes a prefix and later the rest. Scrambles are keyed by
// (seed, pixel), so the points do not depend on the thread that draws them.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "geometry/vec.h"

namespace penumbra {

// pbrt-v3's pixel filters: `box` (1 inside |dx|, |dy| <= radius) and `gaussian`
// (max(0, exp(-alpha dx^2) - exp(-alpha r^2)) times the same in y). Defaults as pbrt-v3:
// box radius 0.5 (each pixel the mean over its own area), gaussian radius 2, alpha 2.
struct PixelFilter {
  enum class Kind { Box, Gaussian };
  Kind kind = Kind::Box;
  double radius = 0.5;
  double alpha = 2.0;

  // "box" or "gaussian" with the defaults above; radius <= 0 keeps the default.
  static PixelFilter make(const std::string& name, double radius = 0, double alpha = 2.0);
  std::string name() const { return kind == Kind::Box ? "box" : "gaussian"; }
  // Weight of a sample at offset (dx, dy) from a pixel centre, in pixel units.
  double weight(double dx, double dy) const;
  // Pixels a sample can reach beyond its own, in each direction: ceil(radius - 0.5).
  int reach() const;
};

class PixelSampler {
 public:
  // The scrambles of one pixel's position dimensions, hashed once for all its points.
  struct PixelKey {
    uint32_t x, y;
  };
  // n points per pixel (1 <= n <= 2^24).
  PixelSampler(int n, uint64_t seed);
  int count() const { return n_; }
  // Point i of pixel (x, y) in [0, 1)^2, offset from the pixel's top-left corner.
  Vec2 position(int x, int y, int i) const { return position(key(x, y), i); }
  PixelKey key(int x, int y) const { return {scramble_key(x, y, 0, 0), scramble_key(x, y, 1, 0)}; }
  Vec2 position(const PixelKey& k, int i) const { return {point(i, 0, k.x), point(i, 1, k.y)}; }
  // The light sample in [0, 1)^2 that point i of pixel (x, y) takes for emitter k.
  Vec2 light(int x, int y, int i, int k) const;

 private:
  uint32_t scramble_key(int x, int y, int dim, uint32_t salt) const;
  double point(int i, int dim, uint32_t key) const;
  int n_;
  uint64_t seed_;
  std::vector<uint32_t> sobol_;  // n x 4, unscrambled and bit-reversed, point 0 = the origin
};

}  // namespace penumbra
