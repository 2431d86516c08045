// Every input the fuzzers (fuzz/, scripts/fuzz.sh) found a problem with is kept in
// tests/robustness/fuzz_inputs/TARGET/ and replayed here through the same target code, built
// without libFuzzer: the target's checks (scene invariants or one-line InputError for scene
// files; validate() after every insertion, areas tiling the receiver and interior points
// locating back for the mesh) throw instead of aborting, so a regression fails the test.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#define PENUMBRA_FUZZ_REPLAY
#include "../../fuzz/fuzz_json.cpp"
#include "../../fuzz/fuzz_mesh.cpp"
#include "../../fuzz/fuzz_obj.cpp"
#include "test_paths.h"

namespace {

using Target = int (*)(const uint8_t*, size_t);

void replay(const std::string& target, Target run) {
  const std::filesystem::path dir =
      std::filesystem::path(penumbra::testing::source_dir()) / "tests/robustness/fuzz_inputs" / target;
  int n = 0;
  if (!std::filesystem::is_directory(dir)) GTEST_SKIP() << "no saved inputs for " << target << " (nothing found yet)";
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    std::ifstream f(e.path(), std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(f)), {});
    SCOPED_TRACE(e.path().filename().string());
    try {
      run(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
    } catch (const std::exception& ex) { ADD_FAILURE() << ex.what(); }
    ++n;
  }
  EXPECT_GT(n, 0) << "the folder of saved inputs for " << target << " is empty";
}

TEST(FuzzRegression, ObjReader) { replay("fuzz_obj", fuzz_obj_one); }
TEST(FuzzRegression, JsonReader) { replay("fuzz_json", fuzz_json_one); }
TEST(FuzzRegression, MeshInsertion) { replay("fuzz_mesh", fuzz_mesh_one); }
TEST(FuzzRegression, MeshInsertionSegmentsOnly) { replay("fuzz_mesh_segments", fuzz_mesh_segments_one); }

}  // namespace

namespace {

// The scene fuzzers write their inputs to a private directory in /dev/shm; it goes with the
// process (the replay test above used to leave one behind per run).
TEST(FuzzRegression, ScratchDirectoryIsRemoved) {
  std::string path;
  {
    const penumbra::fuzz::ScratchDir dir;
    path = dir.path();
    std::ofstream(path + "/scene.obj") << "v 0 0 0\n";
    ASSERT_TRUE(std::filesystem::exists(path + "/scene.obj"));
  }
  EXPECT_FALSE(std::filesystem::exists(path));
}

}  // namespace
