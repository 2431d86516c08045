// Every input the fuzzers (fuzz/, scripts/fuzz.sh) found a problem with is kept in
// tests/robustness/fuzz_inputs/TARGET/ and replayed here through the same target code, built
// without libFuzzer: the target's checks (scene invariants or one-line InputError for scene
// files; validate_changes() and validate() after every insertion, agreeing, areas tiling the
// receiver and interior points locating back for the mesh) throw instead of aborting, so a
// regression fails the test.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>

#define PENUMBRA_FUZZ_REPLAY
#include "../../fuzz/fuzz_json.cpp"
#include "../../fuzz/fuzz_mesh.cpp"
#include "../../fuzz/fuzz_obj.cpp"
#include "../mesh/receiver_mesh_test_access.h"
#include "test_paths.h"

namespace {

using Target = int (*)(const uint8_t*, size_t);

// The kept inputs of a target; with corpus = true also those of a libFuzzer corpus named by
// PENUMBRA_FUZZ_CORPUS (e.g. build-fuzz/corpus, one folder per target), for longer runs by hand.
std::vector<std::pair<std::string, std::string>> saved_inputs(const std::string& target, bool corpus = false) {
  std::vector<std::filesystem::path> dirs = {std::filesystem::path(penumbra::testing::source_dir()) /
                                             "tests/robustness/fuzz_inputs" / target};
  if (const char* c = std::getenv("PENUMBRA_FUZZ_CORPUS"); corpus && c && *c)
    dirs.push_back(std::filesystem::path(c) / target);
  std::vector<std::pair<std::string, std::string>> r;
  for (const auto& dir : dirs) {
    if (!std::filesystem::is_directory(dir)) continue;
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
      std::ifstream f(e.path(), std::ios::binary);
      r.push_back({e.path().filename().string(), std::string((std::istreambuf_iterator<char>(f)), {})});
    }
  }
  std::sort(r.begin(), r.end());
  return r;
}

void replay(const std::string& target, Target run) {
  int n = 0;
  const auto inputs = saved_inputs(target);
  if (inputs.empty()) GTEST_SKIP() << "no saved inputs for " << target << " (nothing found yet)";
  for (const auto& [name, bytes] : inputs) {
    SCOPED_TRACE(name);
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

// validate_changes() (the fuzzer's check after each insertion) rejects what validate() rejects:
// every saved mesh input is replayed, and after each of its insertions in turn the mesh is
// corrupted in each way of ReceiverMeshTestAccess (what a defect of an insertion
// primitive would leave, on what that insertion changed); then validate() and validate_changes()
// must agree. Each corruption that can be placed must be caught somewhere (else the test could
// not fail).
TEST(FuzzRegression, ValidateChangesCatchesWhatValidateCatches) {
  using Access = penumbra::ReceiverMeshTestAccess;
  struct Stop {};
  std::map<Access::Corruption, int> placed, caught, only_local;
  int cases = 0;
  for (const char* target : {"fuzz_mesh", "fuzz_mesh_segments"})
    for (const auto& [name, bytes] : saved_inputs(target, true))
      for (int s = 1, reached = 1; s <= 48 && reached; ++s)
        for (Access::Corruption k : Access::kAll) {
          SCOPED_TRACE(name + " after insertion " + std::to_string(s) + ", corruption " + std::to_string(int(k)));
          int insertion = 0;
          reached = 0;
          try {
            fuzz_mesh_run(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(),
                          std::string(target) == "fuzz_mesh_segments", StepValidation::Both,
                          [&](penumbra::ReceiverMesh& m, int) {
                            if (++insertion < s) return;
                            reached = 1;
                            if (!Access::corrupt(m, k)) throw Stop{};
                            ++placed[k];
                            const std::string full = m.validate(), local = m.validate_changes();
                            EXPECT_EQ(full.empty(), local.empty())
                                << "validate(): '" << full << "', validate_changes(): '" << local << "'";
                            if (!full.empty()) ++caught[k];
                            if (full.empty() && !local.empty()) ++only_local[k];
                            ++cases;
                            throw Stop{};
                          });
          } catch (const Stop&) {}
        }
  std::printf("[ report ] %d corrupted meshes from the saved fuzz inputs\n", cases);
  for (Access::Corruption k : Access::kAll) {
    std::printf("[ report ] corruption %d: placed %d, caught by validate() %d, by validate_changes() only %d\n", int(k),
                placed[k], caught[k], only_local[k]);
    EXPECT_GT(placed[k], 0) << "corruption " << int(k) << " never placed";
    if (k != Access::Corruption::BentSplit) { EXPECT_GT(caught[k], 0) << "corruption " << int(k) << " never caught"; }
  }
}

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
