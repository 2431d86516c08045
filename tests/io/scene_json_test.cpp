// JSON scenes: the documented example, transforms, and every bad input giving a
// one-line InputError that names the file and the place.
#include <gtest/gtest.h>
#include "io_test_support.h"

#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "io/scene_loader.h"
#include "scene/validate.h"

namespace penumbra {
namespace {

namespace fs = std::filesystem;

using io_test::data;
using io_test::error_of;
std::string write(const std::string& name, const std::string& text) {
  return io_test::write_in("penumbra_json_test", name, text);
}

const char* kFloorAndLamp = R"(
  {"name": "floor", "polygons": [[[0,0,0],[4,0,0],[4,4,0],[0,4,0]]]}],
 "emitters": [{"name": "lamp", "polygon": [[1,1,2.9],[1,2,2.9],[2,2,2.9],[2,1,2.9]], "radiance": 10}]})";

TEST(JsonScene, DocumentedExampleLoads) {
  const Scene s = load_scene(data("room.json"));
  EXPECT_EQ(s.source, data("room.json"));
  // floor, crate, and the chair OBJ's two groups (seat, backrest).
  ASSERT_EQ(s.objects.size(), 4u);
  EXPECT_EQ(s.objects[0].name, "floor");
  EXPECT_EQ(s.objects[0].reflectance[1], 0.8);
  EXPECT_FALSE(s.objects[0].two_sided);
  EXPECT_EQ(s.objects[1].name, "crate");
  EXPECT_EQ(s.objects[1].reflectance[2], 0.2);
  EXPECT_EQ(s.objects[1].polygons.size(), 6u);
  EXPECT_EQ(s.objects[2].name, "chair/seat");
  EXPECT_EQ(s.objects[3].name, "chair/backrest");
  EXPECT_TRUE(s.objects[2].two_sided);
  EXPECT_NEAR(s.objects[2].reflectance[0], 0.6, 1e-6);  // Kd from chair.mtl
  EXPECT_EQ(s.polygons.size(), 1u + 6u + 12u);
  // The chair's seat quads repeat their vertices in the OBJ: welded into a closed box.
  for (PolygonId p : s.objects[2].polygons)
    for (EdgeId e : s.polygons[p].edges) EXPECT_EQ(s.edges[e].polygons.size(), 2u);
  // Transform: seat spans x, y in [-0.2, 0.2] in the OBJ; rotated 90 degrees about z and moved
  // to (3, 1, 0); the backrest (OBJ y in [0.15, 0.2]) ends up at x in [2.8, 2.85].
  Bounds3 back;
  for (PolygonId p : s.objects[3].polygons)
    for (VertexId v : s.polygons[p].vertices) back.extend(s.vertices[v]);
  EXPECT_NEAR(back.lo.x(), 2.8, 1e-12);
  EXPECT_NEAR(back.hi.x(), 2.85, 1e-12);
  EXPECT_NEAR(back.lo.y(), 0.8, 1e-12);
  EXPECT_NEAR(back.hi.z(), 0.9, 1e-12);
  ASSERT_EQ(s.emitters.size(), 1u);
  EXPECT_EQ(s.emitters[0].name, "lamp");
  EXPECT_NEAR(s.emitters[0].normal.z(), -1, 1e-12);
  ASSERT_EQ(s.cameras.size(), 1u);
  EXPECT_EQ(s.cameras[0].eye, Vec3(2, -3, 1.5));
  EXPECT_EQ(s.cameras[0].fov_deg, 50);
  EXPECT_TRUE(s.warnings.empty()) << s.warnings[0];
  EXPECT_TRUE(scene_invariant_violations(s).empty());
}

TEST(JsonScene, TransformsKeepBoxesOutward) {
  const std::string p = write("xf.json", std::string(R"({"objects": [
    {"name": "b", "box": {"min": [0,0,0], "max": [1,2,3]},
     "transform": {"scale": [2, -1, 1], "rotate_deg": [10, 20, 30], "translate": [1, 1, 1]}},)") +
                                             kFloorAndLamp);
  const Scene s = load_scene(p);
  Vec3 c = Vec3::Zero();
  int k = 0;
  for (PolygonId q : s.objects[0].polygons)
    for (VertexId v : s.polygons[q].vertices) c += s.vertices[v], ++k;
  c /= k;
  double area = 0;
  for (PolygonId q : s.objects[0].polygons) {
    EXPECT_GT(s.polygons[q].normal.dot(s.vertex(s.polygons[q], 0) - c), 0);  // still outward (mirrored)
    area += s.polygons[q].area;
  }
  EXPECT_NEAR(area, 2 * (2 * 2 + 2 * 3 + 2 * 3), 1e-9);  // 2 x 2 x 3 after scaling
}

TEST(JsonScene, DefaultCameraWhenNoneGiven) {
  const Scene s = load_scene(write("nocam.json", std::string(R"({"objects": [)") + kFloorAndLamp));
  ASSERT_EQ(s.cameras.size(), 1u);
  EXPECT_EQ(s.cameras[0].name, "default");
  EXPECT_NEAR((s.cameras[0].target - Vec3(2, 2, 1.45)).norm(), 0, 1e-9);
}

// An emitter with a hole: the hole (given counter-clockwise here) is stored clockwise after the
// outer loop, and the area is the ring's.
TEST(JsonScene, EmitterWithAHole) {
  const Scene s = load_scene(write("ring.json", R"({"objects": [
    {"name": "floor", "polygons": [[[0,0,0],[4,0,0],[4,4,0],[0,4,0]]]}],
    "emitters": [{"name": "ring", "polygon": [[1,1,2.9],[1,3,2.9],[3,3,2.9],[3,1,2.9]],
                  "holes": [[[1.5,1.5,2.9],[2.5,1.5,2.9],[2.5,2.5,2.9],[1.5,2.5,2.9]]], "radiance": 10}]})"));
  ASSERT_EQ(s.emitters.size(), 1u);
  const Emitter& e = s.emitters[0];
  ASSERT_EQ(e.loops(), 2);
  EXPECT_NEAR(e.area, 4 - 1, 1e-12);
  const std::vector<Vec3> hole = e.loop(1);
  Vec3 nw = Vec3::Zero();
  for (size_t i = 0; i < hole.size(); ++i) nw += hole[i].cross(hole[(i + 1) % hole.size()]);
  EXPECT_LT(nw.dot(e.normal), 0);  // clockwise about the emitter's normal
}

TEST(JsonScene, UnknownKeysWarn) {
  const Scene s = load_scene(write("unknown.json", std::string(R"({"colour": 1, "objects": [
    {"name": "x", "polygons": [[[0,0,1],[1,0,1],[0,1,1]]], "shiny": true},)") +
                                                       kFloorAndLamp));
  ASSERT_EQ(s.warnings.size(), 2u);
  EXPECT_NE(s.warnings[0].find("unknown.json: unknown key 'colour'"), std::string::npos) << s.warnings[0];
  EXPECT_NE(s.warnings[1].find("unknown.json: objects[0]: unknown key 'shiny'"), std::string::npos) << s.warnings[1];
}

struct Bad {
  const char* name;
  std::string text;
  const char* message;  // expected after "FILE: "
};

TEST(JsonScene, BadInputsGiveOneLineErrors) {
  const std::string lamp = R"({"name": "lamp", "polygon": [[1,1,2.9],[1,2,2.9],[2,2,2.9],[2,1,2.9]], "radiance": 10})";
  auto scene = [&](const std::string& objects, const std::string& emitters) {
    return R"({"objects": [)" + objects + R"(], "emitters": [)" + emitters + "]}";
  };
  const std::string floor = R"({"name": "floor", "polygons": [[[0,0,0],[4,0,0],[4,4,0],[0,4,0]]]})";
  const std::vector<Bad> cases = {
      {"malformed", "{\"objects\": [\n  {\"name\": \"floor\",, }\n]}", "malformed JSON at line 2, column 20"},
      {"truncated", "{\"objects\": [", "malformed JSON at line 1"},
      {"not an object", "[1, 2]", "expected a JSON object"},
      {"no objects", R"({"emitters": []})", "missing key \"objects\""},
      {"no emitters key", R"({"objects": []})", "missing key \"emitters\""},
      {"bad vertex", scene(R"({"name": "c", "polygons": [[[0,0,0],[1,0],[1,1,0]]]}, )" + floor, lamp),
       "objects[0].polygons[0][1]: expected 3 numbers"},
      {"string coordinate", scene(R"({"polygons": [[[0,0,0],[1,"0",0],[1,1,0]]]})", lamp),
       "objects[0].polygons[0][1]: expected 3 numbers"},
      {"two kinds", scene(R"({"polygons": [], "box": {"min": [0,0,0], "max": [1,1,1]}})", lamp),
       "objects[0]: needs exactly one of"},
      {"bad reflectance", scene(R"({"polygons": [[[0,0,0],[1,0,0],[1,1,0]]], "reflectance": "red"})", lamp),
       "objects[0].reflectance: expected a number or 3 numbers"},
      {"bad two_sided", scene(R"({"polygons": [[[0,0,0],[1,0,0],[1,1,0]]], "two_sided": 1})", lamp),
       "objects[0].two_sided: expected true or false"},
      {"bad box", scene(R"({"box": {"min": [0,0,0], "max": [1,0,1]}})", lamp), "objects[0].box: min must be below max"},
      {"infinite coordinate", scene(R"({"name": "c", "polygons": [[[0,0,0],[1e999,0,0],[1,1,0]]]})", lamp),
       "malformed JSON: number overflow parsing '1e999'"},
      {"two vertices", scene(R"({"name": "c", "polygons": [[[0,0,0],[1,0,0]]]})", lamp),
       "objects[0] 'c' polygon 0: fewer than 3 vertices"},
      {"zero area", scene(floor + R"(, {"name": "c", "polygons": [[[0,0,1],[1,0,1],[2,0,1]]]})", lamp),
       "objects[1] 'c' polygon 0: zero area"},
      {"non-planar", scene(R"({"name": "c", "polygons": [[[0,0,0],[1,0,0],[1,1,0.1],[0,1,0]]]})", lamp),
       "objects[0] 'c' polygon 0: not planar"},
      {"self-intersecting", scene(R"({"name": "c", "polygons": [[[0,0,0],[1,1,0],[1,0,0],[0,1,0]]]})", lamp),
       "objects[0] 'c' polygon 0: self-intersecting"},
      {"zero radiance", scene(floor, R"({"name": "lamp", "polygon": [[1,1,2],[1,2,2],[2,2,2]], "radiance": 0})"),
       "emitters[0] 'lamp': emitter has no radiance"},
      {"negative radiance",
       scene(floor, R"({"name": "lamp", "polygon": [[1,1,2],[1,2,2],[2,2,2]], "radiance": [1,-1,1]})"),
       "emitters[0] 'lamp': emitter radiance must be finite and >= 0"},
      {"emitter no polygon", scene(floor, R"({"name": "lamp", "radiance": 1})"),
       "emitters[0]: missing key \"polygon\""},
      {"hole outside",
       scene(floor,
             R"({"name": "ring", "polygon": [[1,1,2],[1,3,2],[3,3,2],[3,1,2]], "holes": [[[4,4,2],[4,5,2],[5,5,2]]], )"
             R"("radiance": 1})"),
       "emitters[0] 'ring': hole 0: not inside the outer loop"},
      {"holes overlap",
       scene(floor, R"({"name": "ring", "polygon": [[1,1,2],[1,3,2],[3,3,2],[3,1,2]], "holes": [)"
                    R"([[1.5,1.5,2],[2.5,1.5,2],[2.5,2.5,2]], [[1.6,1.4,2],[1.8,1.4,2],[1.8,2.6,2]]], "radiance": 1})"),
       "emitters[0] 'ring': hole 1: crosses the emitter's outline or another hole"},
      {"hole not a list",
       scene(floor, R"({"name": "ring", "polygon": [[1,1,2],[1,3,2],[3,3,2]], "holes": 1, )"
                    R"("radiance": 1})"),
       "emitters[0].holes: expected a list of polygons"},
      {"no emitters", scene(floor, ""), "the scene has no emitters"},
      {"no polygons", scene("", lamp), "the scene has no polygons"},
      {"missing obj", scene(R"({"name": "chair", "obj": "nowhere.obj"})", lamp), "objects[0].obj: "},
      {"camera up parallel",
       R"({"objects": [)" + floor + R"(], "emitters": [)" + lamp +
           R"(], "cameras": [{"eye": [0,0,5], "target": [0,0,0], "up": [0,0,1]}]})",
       "camera 'default': up is parallel"},
      {"camera without eye",
       R"({"objects": [)" + floor + R"(], "emitters": [)" + lamp + R"(], "cameras": [{"target": [0,0,0]}]})",
       "cameras[0]: missing key \"eye\""},
  };
  for (const Bad& c : cases) {
    const std::string path = write("bad.json", c.text);
    const std::string m = error_of(path);
    EXPECT_EQ(m.rfind(path + ": ", 0), 0u) << c.name << ": " << m;
    EXPECT_NE(m.find(c.message), std::string::npos) << c.name << ": " << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << c.name << ": " << m;
  }
}

TEST(JsonScene, MissingAndUnreadableFiles) {
  const std::string missing = (io_test::scratch_dir() / "no-such-scene.json").string();
  EXPECT_EQ(error_of(missing), missing + ": cannot open: no such file");
  const fs::path dir = io_test::scratch_dir() / "penumbra_json_test" / "adir.json";
  fs::create_directories(dir);
  EXPECT_EQ(error_of(dir.string()), dir.string() + ": cannot read: is a directory");
  if (::geteuid() == 0) GTEST_SKIP() << "running as root: a file without read permission is still readable";
  const std::string locked = write("locked.json", "{}");
  fs::permissions(locked, fs::perms::none);
  EXPECT_EQ(error_of(locked).rfind(locked + ": cannot open: Permission denied", 0), 0u) << error_of(locked);
}

TEST(SceneLoader, DispatchesOnSpec) {
  EXPECT_EQ(load_scene("builtin:simple").source, "builtin:simple");
  EXPECT_EQ(load_scene(data("room.json")).objects.size(), 4u);
  EXPECT_EQ(load_scene(data("cube-quads.obj")).source, data("cube-quads.obj"));
  const std::string m = error_of("scene.txt");
  EXPECT_EQ(m, "scene.txt: unknown scene type (expected a .json or .obj file, or builtin:NAME)");
}

}  // namespace
}  // namespace penumbra
