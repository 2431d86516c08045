#include "render/image.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace penumbra {

double rmse(const Image& a, const Image& b) {
  if (a.width() != b.width() || a.height() != b.height()) throw std::invalid_argument("rmse: image sizes differ");
  double sum = 0;
  for (size_t i = 0; i < a.pixels().size(); ++i) sum += (a.pixels()[i] - b.pixels()[i]).square().sum();
  return std::sqrt(sum / (3.0 * std::max<size_t>(1, a.pixels().size())));
}

double auto_exposure(const Image& image) {
  std::vector<double> lum;
  lum.reserve(image.pixels().size());
  for (const RGB& p : image.pixels()) {
    const double l = 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
    if (l > 0 && std::isfinite(l)) lum.push_back(l);
  }
  if (lum.empty()) return 1.0;
  const size_t k = std::min(lum.size() - 1, size_t(0.99 * lum.size()));
  std::nth_element(lum.begin(), lum.begin() + k, lum.end());
  return lum[k] > 0 ? 0.9 / lum[k] : 1.0;
}

}  // namespace penumbra
