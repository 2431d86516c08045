// Image against a reference render (another renderer's, or an exact one): RMSE over all channels
// of the pixels kept, and relative to the reference's mean over them.
#pragma once
#include <vector>

#include "render/image.h"

namespace penumbra {

struct ImageDifference {
  double rmse = 0, relative_rmse = 0, mean_test = 0, mean_reference = 0, max_abs_diff = 0;
  long pixels = 0;  // compared
};

// `exclude` (optional, one flag per pixel, row-major) leaves pixels out. Same size required
// (InputError otherwise).
ImageDifference compare_images(const Image& test, const Image& reference, const std::vector<bool>* exclude = nullptr);

// Mean over k x k blocks (width and height divisible by k): with a box filter of radius 0.5,
// a render at 1/k the resolution has exactly these pixel areas.
Image box_downsample(const Image& image, int k);

}  // namespace penumbra
