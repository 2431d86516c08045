// Helpers for end-to-end tests that run the penumbra binary.
#pragma once
#include <sys/wait.h>
#include <unistd.h>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>
#include <vector>

#include "test_paths.h"

namespace penumbra::testing {

struct RunResult {
  int exit_code;
  std::string out, err;
};

// The scratch directories a test process made, removed when it exits (ctest runs thousands of
// processes: left behind, they fill /tmp). PENUMBRA_KEEP_TEST_FILES=1 keeps them for a look.
class ScratchDirs {
 public:
  ~ScratchDirs() {
    const char* keep = std::getenv("PENUMBRA_KEEP_TEST_FILES");
    if (keep && *keep && std::string(keep) != "0") return;
    std::error_code ec;
    for (const auto& d : dirs_) std::filesystem::remove_all(d, ec);
  }
  void add(const std::filesystem::path& d) { dirs_.push_back(d); }

 private:
  std::vector<std::filesystem::path> dirs_;
};
inline ScratchDirs& scratch_dirs() {
  static ScratchDirs dirs;
  return dirs;
}

inline std::string temp_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("penumbra-test-" + name + "-" + std::to_string(::getpid()));
  if (!std::filesystem::exists(d)) scratch_dirs().add(d);
  std::filesystem::create_directories(d);
  return d.string();
}

inline std::string slurp(const std::string& path) {
  std::ifstream f(path);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

inline void write_file(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

// Runs `penumbra ARGS` with stdout and stderr captured in files.
inline RunResult run_penumbra(const std::string& args, const std::string& scratch) {
  const std::string out = scratch + "/stdout.txt", err = scratch + "/stderr.txt";
  // PENUMBRA_BIN selects another build of the binary (CI runs these under AddressSanitizer).
  const char* bin = std::getenv("PENUMBRA_BIN");
  const std::string cmd = (bin && *bin ? std::string(bin) : penumbra_binary()) + " " + args + " >" + out + " 2>" + err;
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), slurp(out), slurp(err)};
}

inline bool shared_scenes_available() { return std::filesystem::exists(shared_dir() + "/scenes"); }

}  // namespace penumbra::testing
