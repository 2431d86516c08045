// Image files: EXR stores linear floats, PNG stores a tone-mapped sRGB rendering of them. The
// format follows the file extension.
#pragma once
#include <string>

#include "render/image.h"

namespace penumbra {

// Writes by extension (.exr linear float, .png sRGB 8-bit with `exposure` scaling, values
// clamped). Throws InputError when the extension is unknown or the file cannot be written.
void write_image(const Image& image, const std::string& path, double exposure = 1.0);
// Throws the same InputError as write_image for an unknown extension, before any work is done.
void check_image_path(const std::string& path);
Image read_exr(const std::string& path);

}  // namespace penumbra
