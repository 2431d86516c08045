// The bad-input contract for outputs (io/output_file.h): a command that fails leaves no output
// file behind — neither a partial one nor its temporary — and never clobbers an existing file.
// Unwritable destinations are found before the work; a write that fails half-way (the file-size
// limit of `ulimit -f`, standing in for a full disk) is removed. Exit code 2, one line naming
// the destination.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "cli/test_support.h"
#include "test_paths.h"

namespace penumbra::testing {
namespace {

namespace fs = std::filesystem;

std::string bin() {
  const char* b = std::getenv("PENUMBRA_BIN");
  return b && *b ? std::string(b) : penumbra_binary();
}

// Runs `penumbra ARGS` in /bin/sh with a file-size limit of `blocks` (0: none); SIGXFSZ is
// ignored so an over-long write fails with EFBIG instead of killing the process.
RunResult run_limited(const std::string& args, const std::string& dir, int blocks) {
  const std::string out = dir + "/stdout.txt", err = dir + "/stderr.txt";
  std::string cmd = "trap '' XFSZ; ";
  if (blocks > 0) cmd += "ulimit -f " + std::to_string(blocks) + "; ";
  cmd += "exec " + bin() + " " + args + " >" + out + " 2>" + err;
  const int status = std::system(("/bin/sh -c \"" + cmd + "\"").c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), slurp(out), slurp(err)};
}

// Files in dir other than the captured stdout/stderr and those listed in `keep`.
std::vector<std::string> stray_files(const std::string& dir, std::vector<std::string> keep = {}) {
  keep.push_back("stdout.txt");
  keep.push_back("stderr.txt");
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (std::find(keep.begin(), keep.end(), e.path().filename().string()) == keep.end())
      out.push_back(e.path().filename().string());
  return out;
}

void expect_one_line_naming(const RunResult& r, const std::string& name) {
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(name), std::string::npos) << r.err;
}

std::string fresh_dir(const std::string& name) {
  const std::string d = temp_dir("output-" + name);
  for (const auto& e : fs::directory_iterator(d)) fs::remove_all(e.path());
  return d;
}

TEST(OutputContract, UnwritableDestinationsFailBeforeTheWork) {
  const std::string d = fresh_dir("unwritable");
  fs::create_directories(d + "/dir.png");
  for (const std::string& args : {
           "render builtin:simple --method primary --width 8 --height 8 -o " + d + "/no/such/dir/out.png",
           "render builtin:simple --method primary --width 8 --height 8 -o " + d + "/dir.png",
           "mesh builtin:simple -o " + d + "/no/such/dir/mesh.json",
           "verify builtin:simple --json " + d + "/no/such/dir/report.json",
       }) {
    SCOPED_TRACE(args);
    const RunResult r = run_limited(args, d, 0);
    expect_one_line_naming(r, "cannot write");
    EXPECT_EQ(stray_files(d, {"dir.png"}), std::vector<std::string>{});
  }
}

TEST(OutputContract, ABadStatsPathLeavesNoImage) {
  const std::string d = fresh_dir("stats");
  const RunResult r = run_limited("render builtin:simple --method primary --width 8 --height 8 -o " + d +
                                      "/out.png --stats " + d + "/missing/stats.json",
                                  d, 0);
  expect_one_line_naming(r, "stats.json");
  EXPECT_EQ(stray_files(d), std::vector<std::string>{});
}

TEST(OutputContract, AWriteFailingHalfWayLeavesNothing) {
  const std::string d = fresh_dir("halfway");
  std::string pts = "x,y,z,nx,ny,nz\n";
  for (int i = 0; i < 400; ++i) pts += std::to_string(-1 + 0.005 * i) + ",0.25,0,0,0,1\n";
  write_file(d + "/points.csv", pts);
  // Each output is well over the 16 blocks (8-16 KiB) the limit allows.
  for (const auto& [args, name] : std::vector<std::pair<std::string, std::string>>{
           {"render builtin:simple --method primary --width 256 --height 256 -o " + d + "/out.exr", "out.exr"},
           {"mesh builtin:simple -o " + d + "/mesh.json", "mesh.json"},
           {"irradiance builtin:simple --points " + d + "/points.csv -o " + d + "/out.csv", "out.csv"},
       }) {
    SCOPED_TRACE(args);
    const RunResult r = run_limited(args, d, 16);
    expect_one_line_naming(r, name);
    EXPECT_EQ(stray_files(d, {"points.csv"}), std::vector<std::string>{});
    // The same command without the limit writes the file: the failure was the write itself.
    const RunResult ok = run_limited(args, d, 0);
    EXPECT_EQ(ok.exit_code, 0) << ok.err;
    EXPECT_TRUE(fs::exists(d + "/" + name));
    EXPECT_GT(fs::file_size(d + "/" + name), 16u * 1024) << "output too small to exceed the limit";
    // A failing rewrite keeps the old file as it was.
    const auto before = slurp(d + "/" + name);
    const RunResult again = run_limited(args, d, 16);
    EXPECT_EQ(again.exit_code, 2) << again.err;
    EXPECT_EQ(slurp(d + "/" + name), before);
    EXPECT_EQ(stray_files(d, {"points.csv", name}), std::vector<std::string>{});
    fs::remove(d + "/" + name);
  }
}

// Bad input (a scene file with an infinite coordinate, a points file with a bad line, a bad
// light path) makes every command that writes files fail with the one-line message, before any
// output exists: no image, mesh, SVG, glTF, CSV, report, stats file or frame is left behind.
TEST(OutputContract, BadInputLeavesNoOutput) {
  const std::string d = fresh_dir("bad-input");
  write_file(d + "/bad.json",
             R"({"objects": [{"name": "floor", "polygons": [[[-2,-2,0],[3,-2,0],[3,3,1e999],[-2,3,0]]]}], )"
             R"("emitters": [{"name": "lamp", "polygon": [[0,0,2],[0,1,2],[1,1,2],[1,0,2]], "radiance": 5}]})");
  write_file(d + "/points.csv", "x,y,z,nx,ny,nz\n0,0,0,0,0,1\n0,0,zero,0,0,1\n");
  write_file(d + "/good.csv", "x,y,z,nx,ny,nz\n0.2,0.3,0,0,0,1\n");
  const std::vector<std::string> inputs = {"bad.json", "points.csv", "good.csv"};
  const std::string bad = d + "/bad.json", st = " --stats " + d + "/stats.json";
  for (const auto& [args, name] : std::vector<std::pair<std::string, std::string>>{
           {"render " + bad + " --width 8 --height 8 -o " + d + "/out.png" + st, "bad.json"},
           {"mesh " + bad + " -o " + d + "/mesh.json --svg " + d + st, "bad.json"},
           {"bake " + bad + " -o " + d + "/out.glb" + st, "bad.json"},
           {"animate " + bad + " --path 0,0,0 --frames 2 --width 8 --height 8 -o " + d + "/frame-%d.png" + st,
            "bad.json"},
           {"verify " + bad + " --json " + d + "/report.json", "bad.json"},
           {"irradiance " + bad + " --points " + d + "/good.csv -o " + d + "/out.csv", "bad.json"},
           {"irradiance builtin:simple --points " + d + "/points.csv -o " + d + "/out.csv", "points.csv"},
           {"animate builtin:simple --path 0,0,zero --frames 2 --width 8 --height 8 -o " + d + "/frame-%d.png" + st,
            "zero"},
       }) {
    SCOPED_TRACE(args);
    const RunResult r = run_limited(args, d, 0);
    expect_one_line_naming(r, name);
    EXPECT_EQ(stray_files(d, inputs), std::vector<std::string>{});
  }
}

// Every scene input a fuzzer found a problem with (tests/robustness/fuzz_inputs/fuzz_obj, _json)
// through every command: each either succeeds or fails with the one-line message naming the file
// (exit 2) and leaves no output behind — never an internal error (exit 1) or a crash.
TEST(OutputContract, FuzzFindingsThroughEveryCommand) {
  int runs = 0;
  for (const char* target : {"fuzz_obj", "fuzz_json"}) {
    const fs::path kept = fs::path(source_dir()) / "tests/robustness/fuzz_inputs" / target;
    if (!fs::is_directory(kept)) continue;
    for (const auto& input : fs::directory_iterator(kept)) {
      const std::string d = fresh_dir(std::string("fuzz-") + target);
      // The targets' formats (fuzz/fuzz_obj.cpp, fuzz/fuzz_json.cpp): the scene, then the file
      // it names after a "%%MTL" / "%%OBJ" line.
      const bool obj = std::string(target) == "fuzz_obj";
      const std::string text = slurp(input.path().string()), mark = obj ? "\n%%MTL\n" : "\n%%OBJ\n";
      const size_t cut = text.find(mark);
      const std::string scene = d + (obj ? "/scene.obj" : "/scene.json");
      write_file(scene, text.substr(0, cut));
      write_file(d + (obj ? "/scene.mtl" : "/part.obj"),
                 cut == std::string::npos ? "" : text.substr(cut + mark.size()));
      write_file(d + "/good.csv", "x,y,z,nx,ny,nz\n0.2,0.3,0,0,0,1\n");
      const std::vector<std::string> inputs = {obj ? "scene.obj" : "scene.json", obj ? "scene.mtl" : "part.obj",
                                               "good.csv"};
      for (const std::string& args : {
               "info " + scene,
               "mesh " + scene + " -o " + d + "/mesh.json --stats " + d + "/stats.json",
               "render " + scene + " --width 8 --height 8 --spp 1 -o " + d + "/out.png",
               "irradiance " + scene + " --points " + d + "/good.csv -o " + d + "/out.csv",
               "backprojection " + scene + " --point 0.2,0.3,0.1",
               "verify " + scene + " --report-only --json " + d + "/report.json",
               "bake " + scene + " --width 8 --height 8 -o " + d + "/out.glb",
               "animate " + scene + " --path 0,0,0 --frames 1 --width 8 --height 8 -o " + d + "/frame-%d.png",
           }) {
        SCOPED_TRACE(input.path().filename().string() + ": " + args);
        const RunResult r = run_limited(args, d, 0);
        ++runs;
        EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 2) << "exit " << r.exit_code << ": " << r.err;
        if (r.exit_code == 2) {
          expect_one_line_naming(r, d + "/");
          EXPECT_EQ(stray_files(d, inputs), std::vector<std::string>{});
        }
        for (const std::string& f : stray_files(d, inputs)) fs::remove_all(d + "/" + f);
      }
    }
  }
  EXPECT_GT(runs, 0) << "no kept fuzz inputs of the scene readers";
}

TEST(OutputContract, DevicesAreWrittenInPlace) {
  const std::string d = fresh_dir("device");
  const RunResult r = run_limited("mesh builtin:simple --stats /dev/null", d, 0);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
}

}  // namespace
}  // namespace penumbra::testing
