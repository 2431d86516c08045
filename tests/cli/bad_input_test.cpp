// Every bad input (docs/SCENES.md, README), through the real binary: exit code 2, exactly one line on
// stderr naming the file (or option) and the problem, and no crash.
#include <gtest/gtest.h>

#include <algorithm>

#include "test_support.h"

namespace penumbra::testing {
namespace {

struct BadCase {
  const char* name;
  const char* file;  // written into the scratch dir ("" for none)
  const char* content;
  const char* args;    // {F} = path of the file, {D} = scratch dir
  const char* expect;  // substring of the message (besides the file name)
};

std::string subst(std::string s, const std::string& f, const std::string& d) {
  for (size_t p; (p = s.find("{F}")) != std::string::npos;) s.replace(p, 3, f);
  for (size_t p; (p = s.find("{D}")) != std::string::npos;) s.replace(p, 3, d);
  return s;
}

const char* kLight = R"("emitters": [{"name": "lamp", "polygon": [[0,0,2],[0,1,2],[1,1,2],[1,0,2]], "radiance": 5}])";

class BadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInput, ExitsTwoWithOneLineNamingTheFile) {
  const BadCase& c = GetParam();
  const std::string dir = temp_dir(std::string("bad-") + c.name);
  const std::string file = dir + "/" + c.file;
  if (*c.file) write_file(file, subst(c.content, file, dir));
  const RunResult r = run_penumbra(subst(c.args, file, dir), dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "stderr must be one line:\n" << r.err;
  if (*c.file) EXPECT_NE(r.err.find(c.file), std::string::npos) << "message must name the file: " << r.err;
  EXPECT_NE(r.err.find(c.expect), std::string::npos) << "expected '" << c.expect << "' in: " << r.err;
}

std::string json_with(const std::string& objects) {
  return std::string("{\"objects\": [") + objects + "], " + kLight + "}";
}

const std::string kFloor = R"({"name": "floor", "polygons": [[[-2,-2,0],[3,-2,0],[3,3,0],[-2,3,0]]]})";
const std::string kInf = json_with(R"({"name": "bad", "polygons": [[[0,0,0],[1,0,0],[1e999,1,0]]]})");
const std::string kTwo = json_with(kFloor + R"(, {"name": "bad", "polygons": [[[0,0,0.5],[1,0,0.5]]]})");
const std::string kZero = json_with(kFloor + R"(, {"name": "bad", "polygons": [[[0,0,0.5],[1,0,0.5],[2,0,0.5]]]})");
const std::string kWarp =
    json_with(kFloor + R"(, {"name": "bad", "polygons": [[[0,0,0.5],[1,0,0.5],[1,1,0.9],[0,1,0.5]]]})");
const std::string kUpward =
    R"({"objects": [)" + kFloor +
    R"(], "emitters": [{"name": "lamp", "polygon": [[0,0,2],[1,0,2],[1,1,2],[0,1,2]], "radiance": 5}]})";
const std::string kDark =
    R"({"objects": [)" + kFloor +
    R"(], "emitters": [{"name": "lamp", "polygon": [[0,0,2],[0,1,2],[1,1,2],[1,0,2]], "radiance": 0}]})";

std::vector<BadCase> cases() {
  static const std::string up = kUpward, inf = kInf, two = kTwo, zero = kZero, warp = kWarp, dark = kDark;
  return {
      {"missing_json", "", "", "render {D}/nowhere.json -o {D}/x.png", "nowhere.json"},
      {"missing_obj", "", "", "info {D}/nowhere.obj", "nowhere.obj"},
      {"malformed_json", "broken.json", "{\"objects\": [ {\"name\": ", "info {F}", "JSON"},
      {"nan_obj", "nan.obj", "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n", "info {F}", "not finite"},
      {"inf_json", "inf.json", inf.c_str(), "info {F}", "1e999"},
      {"too_few_vertices", "two.json", two.c_str(), "info {F}", "3 vertices"},
      {"zero_area", "zero.json", zero.c_str(), "info {F}", "zero area"},
      {"non_planar", "warp.json", warp.c_str(), "info {F}", "planar"},
      {"emitter_facing_nothing", "up.json", up.c_str(), "info {F}", "faces no receiver"},
      {"dark_emitter", "dark.json", dark.c_str(), "info {F}", "radiance"},
      {"malformed_obj", "broken.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 9\n", "info {F}", "broken.obj"},
      {"unknown_builtin", "", "", "info builtin:no-such-scene", "no-such-scene"},
      {"bad_point", "", "", "backprojection builtin:simple --point 1,2", "--point"},
      {"bad_csv", "pts.csv", "x,y,z,nx,ny,nz\n0,0,0,0,0,1\n1,2,oops,0,0,1\n",
       "irradiance builtin:simple --points {F} -o {D}/o.csv", "line 3"},
      {"bad_image_format", "", "", "render builtin:simple --width 8 --height 8 -o {D}/x.bmp", ".bmp"},
      {"unknown_option", "", "", "render builtin:simple --frobnicate -o {D}/x.png", "frobnicate"},
      {"bad_method", "", "", "render builtin:simple --method magic -o {D}/x.png", "magic"},
      {"bad_filter", "", "", "render builtin:simple --filter mitchell -o {D}/x.png", "mitchell"},
      {"crop_outside", "", "", "render builtin:simple --width 8 --height 8 --crop 4,4,8,2 --spp 1 -o {D}/x.png",
       "crop"},
      {"bad_crop", "", "", "render builtin:simple --crop 1,2 -o {D}/x.png", "crop"},
      {"zero_spp", "", "", "render builtin:simple --spp 0 -o {D}/x.png", "spp"},
      {"zero_grid", "", "", "verify builtin:simple --grid 0", "grid"},
      {"polygon_out_of_range", "", "", "verify builtin:simple --polygon 99", "--polygon"},
  };
}

INSTANTIATE_TEST_SUITE_P(Cli, BadInput, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<BadCase>& i) { return std::string(i.param.name); });

}  // namespace
}  // namespace penumbra::testing
