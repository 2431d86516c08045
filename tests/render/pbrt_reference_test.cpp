// The Cornell box against pbrt-v3 (../shared/references: its README says how the reference was
// made — directlighting, 1024 spp, box filter of radius 0.5, 512 x 512, `Scale -1 1 1` for pbrt's
// left-handed camera). Our pixel must be pbrt's pixel: the same area of the same image plane.
// To keep the test short it renders evenly spaced strips of the 512 x 512 image, full width
// (crops give exactly the full image's pixels): their error estimates the whole image's
// without favouring any part of it. explicit: 4 strips of 4 rows (1/32 of the image); mc at
// 1024 spp: 4 single rows. The benchmark (docs/BENCHMARKS.md) compares the whole image.
#include <gtest/gtest.h>

#include <filesystem>

#include "accel/ray_tracer.h"
#include "io/image.h"
#include "io/scene_loader.h"
#include "render/compare.h"
#include "render/estimator.h"
#include "render/renderer.h"
#include "test_paths.h"

namespace penumbra {
namespace {

// Rows first .. first + rows - 1 of each of 4 strips 128 rows apart.
double strips_error(const Scene& scene, const RayTracer& tracer, const IrradianceEstimator* est, const Image& ref,
                    int spp, int first, int rows, const std::string& what) {
  RenderOptions o;
  o.width = o.height = 512;
  o.spp = spp;
  const std::vector<bool> lights = emitter_pixel_mask(scene, scene.cameras.front(), 512, 512, 1);
  double sum_sq = 0, sum_ref = 0, samples = 0;
  long n = 0;
  for (int k = 0; k < 4; ++k) {
    const int y0 = 128 * k + first;
    o.crop = {0, y0, 512, rows};
    RenderStats st;
    const Image img = render(scene, tracer, est, o, &st);
    Image part(512, rows);
    std::vector<bool> skip(size_t(512) * rows);
    for (int y = 0; y < rows; ++y)
      for (int x = 0; x < 512; ++x) {
        part.at(x, y) = ref.at(x, y0 + y);
        skip[size_t(y) * 512 + x] = lights[size_t(y0 + y) * 512 + size_t(x)];
      }
    const ImageDifference d = compare_images(img, part, &skip);
    sum_sq += d.rmse * d.rmse * double(d.pixels);
    sum_ref += d.mean_reference * double(d.pixels);
    samples += st.samples_per_pixel();
    n += d.pixels;
  }
  const double e = std::sqrt(sum_sq / double(n)) / (sum_ref / double(n));
  std::printf("%s %d spp, 4 strips of %d rows (%ld pixels): relative RMSE %.3f %% (%.1f samples per pixel)\n",
              what.c_str(), spp, rows, n, 100 * e, samples / 4);
  return e;
}

class PbrtReference : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = penumbra::testing::shared_dir() + "/references";
    if (!std::filesystem::exists(dir_ + "/cornell.json")) GTEST_SKIP() << dir_ << " absent";
  }
  std::string dir_;
};

TEST_F(PbrtReference, CornellExplicitAt64sppAndMonteCarloAt1024spp) {
  const Scene scene = load_scene(dir_ + "/cornell.json");
  const Image ref = read_exr(dir_ + "/cornell-pbrt-v3-512px-1024spp.exr");
  ASSERT_EQ(ref.width(), 512);
  ASSERT_EQ(ref.height(), 512);
  const RayTracer tracer(scene);
  const auto ex = make_estimator("explicit", scene, tracer, 1);
  const auto mc = make_estimator("mc", scene, tracer, 1);
  EXPECT_LT(strips_error(scene, tracer, ex.get(), ref, 64, 30, 4, "explicit"), 0.005);
  EXPECT_LT(strips_error(scene, tracer, mc.get(), ref, 1024, 101, 1, "mc"), 0.01);
}

// The pixel grid is pbrt's: shifting our image by one pixel either way makes it much worse.
TEST_F(PbrtReference, PixelGridMatchesPbrt) {
  const Scene scene = load_scene(dir_ + "/cornell.json");
  const Image ref = read_exr(dir_ + "/cornell-pbrt-v3-512px-1024spp.exr");
  const RayTracer tracer(scene);
  RenderOptions o;
  o.width = o.height = 512;
  o.spp = 16;
  o.method = "primary";
  // A window with the short box's top against the back and green walls.
  const int kSize = 64;
  const struct { int x, y; } w{352, 320};
  o.crop = {w.x - 1, w.y - 1, kSize + 2, kSize + 2};
  const auto mc = make_estimator("mc", scene, tracer, 1);
  const Image img = render(scene, tracer, mc.get(), o, nullptr);
  double err[3][3];
  for (int sy = -1; sy <= 1; ++sy)
    for (int sx = -1; sx <= 1; ++sx) {
      Image ours(kSize, kSize), part(kSize, kSize);
      for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x)
          ours.at(x, y) = img.at(x + 1 + sx, y + 1 + sy), part.at(x, y) = ref.at(w.x + x, w.y + y);
      err[sy + 1][sx + 1] = compare_images(ours, part).relative_rmse;
    }
  for (int sy = 0; sy < 3; ++sy)
    for (int sx = 0; sx < 3; ++sx)
      if (sx != 1 || sy != 1) EXPECT_GT(err[sy][sx], 2 * err[1][1]) << "shift " << sx - 1 << "," << sy - 1;
}

}  // namespace
}  // namespace penumbra
