#include "render/pixel_sampler.h"

#include <boost/random/sobol.hpp>

#include <algorithm>
#include <bit>
#include <cmath>

#include "scene/error.h"

namespace penumbra {

PixelFilter PixelFilter::make(const std::string& name, double radius, double alpha) {
  PixelFilter f;
  if (name == "box") {
    f.kind = Kind::Box;
    f.radius = 0.5;
  } else if (name == "gaussian") {
    f.kind = Kind::Gaussian;
    f.radius = 2.0;
  } else {
    throw InputError("unknown filter '" + name + "' (expected box or gaussian)");
  }
  if (radius > 0) f.radius = radius;
  if (!(alpha > 0)) throw InputError("filter alpha must be positive");
  f.alpha = alpha;
  return f;
}

double PixelFilter::weight(double dx, double dy) const {
  if (std::abs(dx) > radius || std::abs(dy) > radius) return 0;
  if (kind == Kind::Box) return 1;
  const double e = std::exp(-alpha * radius * radius);
  return std::max(0.0, std::exp(-alpha * dx * dx) - e) * std::max(0.0, std::exp(-alpha * dy * dy) - e);
}

int PixelFilter::reach() const { return std::max(0, int(std::ceil(radius - 0.5 - 1e-12))); }

namespace {

// Burley's hash-based Owen scramble: bits reversed so the Laine-Karras permutation, whose
// output bit j depends only on input bits <= j, scrambles each binary digit by the digits above
// it — a nested uniform scramble.
uint32_t laine_karras(uint32_t x, uint32_t seed) {
  x += seed;
  x ^= x * 0x6c50b47cu;
  x ^= x * 0xb82f1e52u;
  x ^= x * 0xc7afe638u;
  x ^= x * 0x8d22f6e6u;
  return x;
}

uint32_t reverse_bits(uint32_t x) {
  x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
  x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
  x = ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
  x = ((x >> 8) & 0x00ff00ffu) | ((x & 0x00ff00ffu) << 8);
  return (x >> 16) | (x << 16);
}

uint64_t mix64(uint64_t z) {  // splitmix64's finaliser
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace

PixelSampler::PixelSampler(int n, uint64_t seed) : n_(n), seed_(seed) {
  if (n < 1 || n > (1 << 24)) throw InputError("samples per pixel must be in [1, 16777216]");
  sobol_.assign(size_t(n) * 4, 0);
  // Boost's generator starts at the sequence's second point; the first is the origin, and with
  // it every prefix of 2^m points is a net.
  boost::random::sobol_engine<uint32_t, 32, boost::random::default_sobol_table> gen(4);
  for (size_t i = 4; i < sobol_.size(); ++i) sobol_[i] = reverse_bits(gen());
}

uint32_t PixelSampler::scramble_key(int x, int y, int dim, uint32_t salt) const {
  return uint32_t(
      mix64(seed_ ^ mix64((uint64_t(uint32_t(x)) << 32 | uint32_t(y)) ^ mix64(uint64_t(dim) << 32 | salt))));
}

double PixelSampler::point(int i, int dim, uint32_t key) const {
  return reverse_bits(laine_karras(sobol_[size_t(i) * 4 + dim], key)) * (1.0 / 4294967296.0);
}

Vec2 PixelSampler::light(int x, int y, int i, int k) const {
  return {point(i, 2, scramble_key(x, y, 2, uint32_t(k) + 1)), point(i, 3, scramble_key(x, y, 3, uint32_t(k) + 1))};
}

}  // namespace penumbra
