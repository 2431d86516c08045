// The mesh file (`penumbra mesh -o`) is a function of the input: no timings in it, and the same
// bytes whatever the thread count (emitters and wedges are processed in parallel, results are
// kept in a fixed order).
#include <gtest/gtest.h>

#include "cli/test_support.h"

using namespace penumbra::testing;

namespace {

std::string mesh_file(const std::string& scene, const std::string& extra, int threads, const std::string& dir) {
  const std::string out = dir + "/mesh-" + std::to_string(threads) + ".json";
  const RunResult r =
      run_penumbra("mesh " + scene + " " + extra + " --threads " + std::to_string(threads) + " -o " + out, dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return slurp(out);
}

void expect_same_file_for_1_and_2_threads(const std::string& scene, const std::string& extra) {
  const std::string dir = temp_dir("mesh-file");
  const std::string one = mesh_file(scene, extra, 1, dir), two = mesh_file(scene, extra, 2, dir);
  ASSERT_GT(one.size(), 1000u) << scene;
  EXPECT_TRUE(one == two) << scene << " " << extra << ": the mesh file differs between 1 and 2 threads";
  EXPECT_EQ(one.find("time"), std::string::npos) << scene << ": the mesh file holds a timing";
  // Another run with the same thread count (timings would differ here first).
  EXPECT_TRUE(mesh_file(scene, extra, 2, dir) == two) << scene << ": two runs differ";
}

}  // namespace

TEST(MeshFile, SameBytesForOneAndTwoThreads) {
  expect_same_file_for_1_and_2_threads("builtin:table", "");
  expect_same_file_for_1_and_2_threads("builtin:cornell", "--events all --backprojection explicit");
}

TEST(MeshFile, SameBytesForOneAndTwoThreadsWithSeveralEmitters) {
  if (!shared_scenes_available()) GTEST_SKIP() << "needs ../shared/scenes";
  expect_same_file_for_1_and_2_threads(shared_dir() + "/scenes/peer-models/four-lights.obj", "--events all");
}

TEST(MeshFile, StatsFileKeepsTheTimings) {
  const std::string dir = temp_dir("mesh-stats");
  const RunResult r = run_penumbra("mesh builtin:simple --stats " + dir + "/stats.json", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string stats = slurp(dir + "/stats.json");
  EXPECT_NE(stats.find("\"time_s\""), std::string::npos);
  EXPECT_NE(stats.find("\"bp_time_s\""), std::string::npos);
}
