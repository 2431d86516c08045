// Shared by the fuzz targets: findings, a private scratch directory per fuzzing process (the
// scene readers take paths, as the command line does), and the bad-input contract checked on
// every scene input: a loader either returns a scene whose invariants hold or throws one InputError whose
// message is one line naming the file; anything else (another exception, a sanitizer report, a
// hang) is a finding.
#pragma once
#include <unistd.h>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "scene/error.h"
#include "scene/scene.h"
#include "scene/validate.h"

namespace penumbra::fuzz {

// Removed with its files when the process exits normally (the replay test, a libFuzzer run that
// ends at -max_total_time); a crashing fuzzer leaves it behind with the input that crashed.
class ScratchDir {
 public:
  ScratchDir() {
    // tmpfs when there is one: on ext4 each rewrite of a truncated file flushes it to disk on
    // close, which costs more than parsing it.
    std::error_code ec;
    const std::filesystem::path base = std::filesystem::is_directory("/dev/shm", ec)
                                           ? std::filesystem::path("/dev/shm")
                                           : std::filesystem::temp_directory_path();
    path_ = (base / "penumbra-fuzz-XXXXXX").string();
    if (!mkdtemp(path_.data())) std::abort();
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

inline const std::string& scratch_dir() {
  static const ScratchDir dir;
  return dir.path();
}

inline std::string write_file(const std::string& name, std::string_view text) {
  const std::string p = scratch_dir() + "/" + name;
  std::ofstream(p, std::ios::binary | std::ios::trunc).write(text.data(), std::streamsize(text.size()));
  return p;
}

// A broken contract. Under libFuzzer it aborts (the input is saved as an artifact); when the
// regression test replays saved inputs (PENUMBRA_FUZZ_REPLAY) it throws, so the test fails.
// With PENUMBRA_FUZZ_FINDINGS=DIR a campaign goes on past findings instead: the input and the
// message are saved in DIR (finding-HASH, finding-HASH.txt) and the execution ends normally, so
// the process is not restarted after each one (a restart re-runs the whole corpus; fuzz_mesh
// met a known finding every few thousand executions and spent its time restarting).
struct Finding : std::runtime_error {
  using std::runtime_error::runtime_error;
};
inline const char* findings_dir() {
  static const char* dir = std::getenv("PENUMBRA_FUZZ_FINDINGS");
  return dir && *dir ? dir : nullptr;
}
[[noreturn]] inline void finding(const std::string& what) {
#ifdef PENUMBRA_FUZZ_REPLAY
  throw Finding(what);
#else
  if (findings_dir()) throw Finding(what);
  std::fprintf(stderr, "FUZZ FINDING: %s\n", what.c_str());
  std::abort();
#endif
}

#ifndef PENUMBRA_FUZZ_REPLAY
// Runs one libFuzzer execution; under PENUMBRA_FUZZ_FINDINGS a finding is saved, not fatal.
template <class Run>
int run_input(const uint8_t* data, size_t size, Run&& run) {
  if (!findings_dir()) return run(data, size);
  try {
    return run(data, size);
  } catch (const Finding& f) {
    const std::string bytes(reinterpret_cast<const char*>(data), size);
    char name[32];
    std::snprintf(name, sizeof name, "finding-%016zx", std::hash<std::string>{}(bytes));
    const std::string base = std::string(findings_dir()) + "/" + name;
    std::ofstream(base, std::ios::binary) << bytes;
    std::ofstream(base + ".txt") << f.what() << "\n";
    return 0;
  }
}
#endif

// Runs `load` (returning a Scene) under the contract.
template <class Load>
void check_contract(Load&& load) {
  try {
    const Scene s = load();
    const auto bad = scene_invariant_violations(s, 1);
    if (!bad.empty()) finding("loaded scene violates an invariant: " + bad[0]);
  } catch (const InputError& e) {
    const std::string m = e.what();
    if (m.empty() || m.find('\n') != std::string::npos) finding("error message is not one line: " + m);
    if (m.rfind(scratch_dir(), 0) != 0) finding("error message does not start with the file: " + m);
  } catch (const Finding&) { throw; } catch (const std::exception& e) {
    finding(std::string("exception other than InputError: ") + e.what());
  }
}

}  // namespace penumbra::fuzz
