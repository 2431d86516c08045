// Helpers shared by the scene-file tests: test data paths, scratch files, load errors.
#pragma once
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "io/scene_loader.h"
#include "scene/error.h"
#include "test_paths.h"

namespace penumbra::io_test {

inline std::string data(const std::string& name) { return penumbra::testing::source_dir() + "/tests/data/" + name; }

// This test process's own scratch directory. ctest runs every test in its own process, several at a
// time, so a fixed name under TempDir() would let one test truncate a file another is reading.
inline std::filesystem::path scratch_dir() {
  return std::filesystem::path(::testing::TempDir()) / ("penumbra-io-" + std::to_string(::getpid()));
}

// Writes `text` to a fresh file `name` in the directory `dir` of this process's scratch directory.
inline std::string write_in(const std::string& dir, const std::string& name, const std::string& text) {
  const std::filesystem::path d = scratch_dir() / dir;
  std::filesystem::create_directories(d);
  const std::filesystem::path p = d / name;
  std::ofstream(p) << text;
  return p.string();
}

// The InputError message of loading `path`, or "(no error)".
inline std::string error_of(const std::string& path) {
  try {
    load_scene(path);
  } catch (const InputError& e) { return e.what(); }
  return "(no error)";
}

}  // namespace penumbra::io_test
