#include "io/image.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "io/output_file.h"
#include "scene/error.h"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb_image_write.h>
#pragma GCC diagnostic pop

namespace penumbra {
namespace {

std::string extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

double srgb_encode(double v) {
  v = std::clamp(v, 0.0, 1.0);
  return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
}

void write_exr(const Image& image, const std::string& path) {
  const int w = image.width(), h = image.height();
  std::vector<float> r(size_t(w) * h), g(r.size()), b(r.size());
  for (size_t i = 0; i < r.size(); ++i) {
    r[i] = float(image.pixels()[i][0]);
    g[i] = float(image.pixels()[i][1]);
    b[i] = float(image.pixels()[i][2]);
  }
  Imf::Header header(w, h);
  header.compression() = Imf::ZIP_COMPRESSION;
  for (const char* c : {"R", "G", "B"}) header.channels().insert(c, Imf::Channel(Imf::FLOAT));
  Imf::FrameBuffer fb;
  const size_t xs = sizeof(float), ys = sizeof(float) * w;
  fb.insert("R", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(r.data()), xs, ys));
  fb.insert("G", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(g.data()), xs, ys));
  fb.insert("B", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(b.data()), xs, ys));
  try {
    Imf::OutputFile file(path.c_str(), header);
    file.setFrameBuffer(fb);
    file.writePixels(h);
  } catch (const std::exception& e) { throw InputError(path + ": cannot write EXR (" + e.what() + ")"); }
}

}  // namespace

void check_image_path(const std::string& path) {
  const std::string ext = extension(path);
  if (ext != ".exr" && ext != ".png")
    throw InputError(path + ": unknown image format '" + ext + "' (use .exr or .png)");
}

void write_image(const Image& image, const std::string& path, double exposure) {
  check_image_path(path);
  const std::string ext = extension(path);
  if (ext == ".exr") return write_output_file(path, [&](const std::string& target) { write_exr(image, target); });
  std::vector<unsigned char> bytes(size_t(image.width()) * image.height() * 3);
  for (size_t i = 0; i < image.pixels().size(); ++i)
    for (int c = 0; c < 3; ++c)
      bytes[3 * i + c] = (unsigned char)std::lround(255.0 * srgb_encode(exposure * image.pixels()[i][c]));
  write_output_file(path, [&](const std::string& target) {
    if (!stbi_write_png(target.c_str(), image.width(), image.height(), 3, bytes.data(), image.width() * 3))
      throw InputError(target + ": cannot write PNG");
  });
}

Image read_exr(const std::string& path) {
  try {
    Imf::InputFile file(path.c_str());
    const Imath::Box2i dw = file.header().dataWindow();
    const int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
    std::vector<float> ch[3];
    Imf::FrameBuffer fb;
    const char* names[3] = {"R", "G", "B"};
    for (int c = 0; c < 3; ++c) {
      ch[c].assign(size_t(w) * h, 0.f);
      char* base = reinterpret_cast<char*>(ch[c].data()) - (dw.min.x + size_t(dw.min.y) * w) * sizeof(float);
      fb.insert(names[c], Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * w));
    }
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    Image img(w, h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const size_t i = size_t(y) * w + x;
        img.at(x, y) = RGB(ch[0][i], ch[1][i], ch[2][i]);
      }
    return img;
  } catch (const std::exception& e) { throw InputError(path + ": cannot read EXR (" + e.what() + ")"); }
}

}  // namespace penumbra
