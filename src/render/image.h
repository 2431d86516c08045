// Linear RGB float images (the renderer's output; io/image.h reads and writes them as EXR or PNG).
#pragma once
#include <vector>

#include "geometry/vec.h"

namespace penumbra {

class Image {
 public:
  Image() = default;
  Image(int width, int height) : width_(width), height_(height), pixels_(size_t(width) * height, RGB::Zero()) {}
  int width() const { return width_; }
  int height() const { return height_; }
  RGB& at(int x, int y) { return pixels_[size_t(y) * width_ + x]; }
  const RGB& at(int x, int y) const { return pixels_[size_t(y) * width_ + x]; }
  const std::vector<RGB>& pixels() const { return pixels_; }

 private:
  int width_ = 0, height_ = 0;
  std::vector<RGB> pixels_;
};

// Root-mean-square difference over all channels of all pixels (same size required).
double rmse(const Image& a, const Image& b);

// Exposure that maps the 99th percentile of luminance to 0.9 before the sRGB curve, so a PNG of
// any scene is legible without a user-chosen scale.
double auto_exposure(const Image& image);

}  // namespace penumbra
