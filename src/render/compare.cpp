#include "render/compare.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "scene/error.h"

namespace penumbra {

ImageDifference compare_images(const Image& a, const Image& b, const std::vector<bool>* exclude) {
  if (a.width() != b.width() || a.height() != b.height())
    throw InputError("images differ in size (" + std::to_string(a.width()) + "x" + std::to_string(a.height()) +
                     " and " + std::to_string(b.width()) + "x" + std::to_string(b.height()) + ")");
  ImageDifference d;
  double sum_sq = 0;
  for (size_t i = 0; i < a.pixels().size(); ++i) {
    if (exclude && i < exclude->size() && (*exclude)[i]) continue;
    ++d.pixels;
    d.mean_test += a.pixels()[i].mean();
    d.mean_reference += b.pixels()[i].mean();
    sum_sq += (a.pixels()[i] - b.pixels()[i]).square().sum();
    d.max_abs_diff = std::max(d.max_abs_diff, (a.pixels()[i] - b.pixels()[i]).abs().maxCoeff());
  }
  if (d.pixels == 0) return d;
  d.mean_test /= double(d.pixels);
  d.mean_reference /= double(d.pixels);
  d.rmse = std::sqrt(sum_sq / (3.0 * double(d.pixels)));
  d.relative_rmse = d.mean_reference > 0 ? d.rmse / d.mean_reference : 0.0;
  return d;
}

Image box_downsample(const Image& img, int k) {
  if (k < 1 || img.width() % k || img.height() % k)
    throw InputError("downsampling by " + std::to_string(k) + " needs a size divisible by it");
  Image out(img.width() / k, img.height() / k);
  for (int y = 0; y < out.height(); ++y)
    for (int x = 0; x < out.width(); ++x) {
      RGB s = RGB::Zero();
      for (int j = 0; j < k; ++j)
        for (int i = 0; i < k; ++i) s += img.at(x * k + i, y * k + j);
      out.at(x, y) = s / double(k * k);
    }
  return out;
}

}  // namespace penumbra
