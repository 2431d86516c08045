// `penumbra animate` through the real binary: bad input exits 2 with one line naming what is
// wrong and writes no file; a frame that cannot be written leaves none of the frames behind;
// a good run writes every frame and the per-frame statistics.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>

#include "test_support.h"

namespace penumbra::testing {
namespace {

namespace fs = std::filesystem;

size_t files_in(const std::string& dir) {
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.path().filename().string().rfind("std", 0) != 0;
  return n;
}

struct BadCase {
  const char* name;
  const char* args;    // {D} = scratch dir
  const char* expect;  // substring of the one-line message
};

class AnimateBadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(AnimateBadInput, ExitsTwoOneLineNoFiles) {
  const BadCase& c = GetParam();
  const std::string dir = temp_dir(std::string("animate-bad-") + c.name);
  std::string args = c.args;
  for (size_t p; (p = args.find("{D}")) != std::string::npos;) args.replace(p, 3, dir);
  const RunResult r = run_penumbra("animate builtin:simple --width 16 --height 12 " + args, dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "stderr must be one line:\n" << r.err;
  EXPECT_NE(r.err.find(c.expect), std::string::npos) << "expected '" << c.expect << "' in: " << r.err;
  EXPECT_EQ(files_in(dir), 0u) << "no file may be written";
}

INSTANTIATE_TEST_SUITE_P(
    Cases, AnimateBadInput,
    ::testing::Values(BadCase{"path_two", "--path 1,2 --frames 3 -o {D}/f%d.png", "--path"},
                      BadCase{"path_word", "--path '0,0,0;a,0,0' --frames 3 -o {D}/f%d.png", "--path: keyframe 1"},
                      BadCase{"path_trailing", "--path '0,0,0;' --frames 3 -o {D}/f%d.png", "--path"},
                      BadCase{"path_nan", "--path nan,0,0 --frames 3 -o {D}/f%d.png", "--path"},
                      BadCase{"frames_zero", "--path 0,0,0 --frames 0 -o {D}/f%d.png", "--frames"},
                      BadCase{"frames_negative", "--path 0,0,0 --frames -4 -o {D}/f%d.png", "--frames"},
                      BadCase{"emitter_name", "--path 0,0,0 --frames 2 --emitter nosuch -o {D}/f%d.png",
                              "no emitter 'nosuch'"},
                      BadCase{"emitter_index", "--path 0,0,0 --frames 2 --emitter 3 -o {D}/f%d.png", "no emitter '3'"},
                      BadCase{"pattern_none", "--path 0,0,0 --frames 2 -o {D}/frame.png", "has no %d"},
                      BadCase{"pattern_two", "--path 0,0,0 --frames 2 -o {D}/f%d-%d.png", "more than one"},
                      BadCase{"pattern_other", "--path 0,0,0 --frames 2 -o {D}/f%s.png", "not %d"},
                      BadCase{"pattern_extension", "--path 0,0,0 --frames 2 -o {D}/f%d.jpg", ".jpg"},
                      BadCase{"pattern_directory", "--path 0,0,0 --frames 2 -o {D}/nodir/f%d.png", "no directory"},
                      BadCase{"method", "--path 0,0,0 --frames 2 --method interp -o {D}/f%d.png", "--method"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(AnimateCli, PrimaryHitsTooLargeIsBadInput) {
  const std::string dir = temp_dir("animate-spp");
  const RunResult r = run_penumbra(
      "animate builtin:simple --path 0,0,0 --frames 2 --width 8192 --height 8192 --spp 64 -o " + dir + "/f%d.png", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("--spp"), std::string::npos) << r.err;
  EXPECT_EQ(files_in(dir), 0u);
}

TEST(AnimateCli, WritesEveryFrameAndStatistics) {
  const std::string dir = temp_dir("animate-good");
  const RunResult r = run_penumbra(
      "animate builtin:simple --path '0,0,0;0.4,0.2,0' --frames 3 --width 32 --height 24 "
      "--threads 2 --stats " +
          dir + "/stats.json -o " + dir + "/frame-%03d.exr",
      dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"frame-000.exr", "frame-001.exr", "frame-002.exr"}) EXPECT_TRUE(fs::exists(dir + "/" + f)) << f;
  EXPECT_EQ(files_in(dir), 4u) << "three frames and the statistics, no temporaries";
  const nlohmann::json j = nlohmann::json::parse(slurp(dir + "/stats.json"));
  ASSERT_EQ(j["per_frame"].size(), 3u);
  for (const char* k : {"wedges_s", "cast_s", "insert_s", "backprojection_s", "shading_s", "writing_s", "total_s"}) {
    EXPECT_TRUE(j["mean"].contains(k)) << k;
    EXPECT_TRUE(j["per_frame"][1].contains(k)) << k;
  }
  EXPECT_GT(j["per_frame"][2]["mesh"]["faces"].get<long>(), 10);
  EXPECT_EQ(j["per_frame"][2]["offset"][0].get<double>(), 0.4);
}

TEST(AnimateCli, AFrameThatCannotBeWrittenLeavesNoFrames) {
  const std::string dir = temp_dir("animate-fail");
  fs::create_directories(dir + "/f2.png");  // frame 2's name is taken by a directory
  const RunResult r =
      run_penumbra("animate builtin:simple --path 0,0,0 --frames 4 --width 16 --height 12 -o " + dir + "/f%d.png", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("f2.png"), std::string::npos) << r.err;
  EXPECT_EQ(files_in(dir), 1u) << "only the directory that was there before";
}

}  // namespace
}  // namespace penumbra::testing
