// OBJ + MTL scenes: welding of repeated vertices, Ke emitters, Kd reflectance,
// groups as objects, malformed files with line numbers, and the real scenes in ../shared.
#include <gtest/gtest.h>
#include "io_test_support.h"

#include <filesystem>
#include <fstream>
#include <set>

#include "io/scene_loader.h"
#include "scene/validate.h"

namespace penumbra {
namespace {

namespace fs = std::filesystem;

fs::path shared() { return fs::path(penumbra::testing::shared_dir()) / "scenes"; }
using io_test::data;
using io_test::error_of;
std::string write(const std::string& name, const std::string& text) {
  return io_test::write_in("penumbra_obj_test", name, text);
}

TEST(ObjScene, SeparateQuadsOfACubeAreWelded) {
  const Scene s = load_scene(data("cube-quads.obj"));
  ASSERT_EQ(s.objects.size(), 2u);
  EXPECT_EQ(s.objects[0].name, "floor");
  const Object& cube = s.objects[1];
  EXPECT_EQ(cube.name, "cube");
  ASSERT_EQ(cube.polygons.size(), 6u);
  std::set<VertexId> verts;
  std::set<EdgeId> edges;
  for (PolygonId p : cube.polygons) {
    verts.insert(s.polygons[p].vertices.begin(), s.polygons[p].vertices.end());
    edges.insert(s.polygons[p].edges.begin(), s.polygons[p].edges.end());
  }
  EXPECT_EQ(verts.size(), 8u);
  EXPECT_EQ(edges.size(), 12u);
  for (EdgeId e : edges) EXPECT_EQ(s.edges[e].polygons.size(), 2u);
  // Kd -> reflectance, OBJ objects two-sided, Ke -> emitter (not a polygon).
  EXPECT_NEAR(cube.reflectance[2], 0.9, 1e-6);
  EXPECT_TRUE(cube.two_sided);
  EXPECT_EQ(s.polygons.size(), 7u);
  ASSERT_EQ(s.emitters.size(), 1u);
  EXPECT_EQ(s.emitters[0].name, "light");
  EXPECT_EQ(s.emitters[0].radiance[0], 5);
  EXPECT_EQ(s.emitters[0].radiance[2], 3);
  EXPECT_NEAR(s.emitters[0].normal.y(), -1, 1e-12);
  EXPECT_EQ(s.cameras[0].up, Vec3::UnitY());  // inferred from the light facing -y
  EXPECT_TRUE(s.warnings.empty()) << s.warnings[0];
}

TEST(ObjScene, UnnamedFacesAreGroupedPerMaterial) {
  write("twomat.mtl", "newmtl a\nKd 0.1 0.2 0.3\nnewmtl b\nKd 0.4 0.5 0.6\nnewmtl lamp\nKe 1 1 1\n");
  const std::string p = write("twomat.obj",
                              "mtllib twomat.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 2\nv 0 1 2\nv 1 1 2\n"
                              "usemtl a\nf 1 2 3\nusemtl b\nf 1 3 4\nusemtl lamp\nf 5 6 7\n");
  const Scene s = load_scene(p);
  ASSERT_EQ(s.objects.size(), 2u);
  EXPECT_EQ(s.objects[0].name, "a");
  EXPECT_EQ(s.objects[1].name, "b");
  EXPECT_NEAR(s.objects[1].reflectance[0], 0.4, 1e-6);
  ASSERT_EQ(s.emitters.size(), 1u);
}

TEST(ObjScene, NegativeIndicesAndNamedObjects) {
  write("neg.mtl", "newmtl lamp\nKe 2 2 2\n");
  const std::string p = write("neg.obj",
                              "mtllib neg.mtl\no ground\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf -4/1 -3 -2 -1\n"
                              "o lamp\nusemtl lamp\nv 0 0 2\nv 0 0.5 2\nv 0.5 0 2\nf -3 -2 -1\n");
  const Scene s = load_scene(p);
  ASSERT_EQ(s.objects.size(), 1u);
  EXPECT_EQ(s.objects[0].name, "ground");
  EXPECT_EQ(s.polygons[0].vertices.size(), 4u);  // quads stay quads
  EXPECT_NEAR(s.polygons[0].area, 4.0, 1e-12);
  ASSERT_EQ(s.emitters.size(), 1u);
  EXPECT_EQ(s.emitters[0].name, "lamp");
  EXPECT_NEAR(s.emitters[0].normal.z(), -1, 1e-12);
}

TEST(ObjScene, EmitterWoundAgainstItsNormalsFollowsTheNormals) {
  write("flip.mtl", "newmtl floor\nKd 0.5 0.5 0.5\nnewmtl lamp\nKe 3 3 3\n");
  const std::string p = write("flip.obj",
                              "mtllib flip.mtl\nv -1 0 -1\nv -1 0 1\nv 1 0 1\nv 0 2 0\nv 1 2 0\nv 0 2 1\n"
                              "vn 0 -1 0\ng floor\nusemtl floor\nf 1 2 3\n"
                              "g lamp\nusemtl lamp\nf 4//1 6//1 5//1\n");  // wound to face +y, normals say -y
  const Scene s = load_scene(p);
  ASSERT_EQ(s.emitters.size(), 1u);
  EXPECT_NEAR(s.emitters[0].normal.y(), -1, 1e-12);
  ASSERT_EQ(s.warnings.size(), 1u);
  EXPECT_NE(s.warnings[0].find("reversed to follow the normals"), std::string::npos) << s.warnings[0];
}

// A light box modelled as a closed solid of 12 triangles (outward winding) over a floor: each
// pair of coplanar triangles is one quad light, and the top, which faces no receiver, is skipped
// with one warning (no error).
TEST(ObjScene, ClosedLightBoxMergesItsTrianglesAndSkipsTheTop) {
  write("box.mtl", "newmtl floor\nKd 0.5 0.5 0.5\nnewmtl lamp\nKe 3 3 3\n");
  std::string obj = "mtllib box.mtl\nv -5 -5 0\nv 5 -5 0\nv 5 5 0\nv -5 5 0\ng floor\nusemtl floor\nf 1 2 3 4\n";
  for (int i = 0; i < 8; ++i)  // corners: bit 0 x, bit 1 y, bit 2 z; the box [0,1]^2 x [2,2.5]
    obj += "v " + std::to_string(i & 1) + " " + std::to_string((i >> 1) & 1) + " " + ((i & 4) ? "2.5" : "2") + "\n";
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  obj += "g lamp\nusemtl lamp\n";
  for (const auto& q : quads) {
    auto v = [&](int k) { return std::to_string(5 + q[k]); };
    obj += "f " + v(0) + " " + v(1) + " " + v(2) + "\nf " + v(0) + " " + v(2) + " " + v(3) + "\n";
  }
  const Scene s = load_scene(write("box.obj", obj));
  ASSERT_EQ(s.emitters.size(), 5u);  // bottom and four sides face the floor
  for (const Emitter& e : s.emitters) {
    EXPECT_EQ(e.vertices.size(), 4u) << e.name;
    EXPECT_NEAR(e.area, e.normal.z() != 0 ? 1.0 : 0.5, 1e-12) << e.name;
    EXPECT_LT(e.normal.z(), 0.5) << e.name;  // not the top
  }
  int skipped = 0;
  for (const std::string& w : s.warnings) skipped += w.find("faces no receiver") != std::string::npos;
  EXPECT_EQ(skipped, 1);
}

TEST(ObjScene, RealModelQuirksAreWarningsNotErrors) {
  // A slightly non-planar quad (split into triangles) and a zero-area triangle (dropped).
  const std::string p = write("quirks.obj",
                              "v 0 0 0\nv 4 0 0\nv 4 4 0.01\nv 0 4 0\nv 1 1 0\nv 2 1 0\nv 3 1 0\n"
                              "g floor\nf 1 2 3 4\nf 5 6 7\nv 0 0 3\nv 0 1 3\nv 1 1 3\n"
                              "mtllib quirks.mtl\ng lamp\nusemtl lamp\nf 8 9 10\n");
  write("quirks.mtl", "newmtl lamp\nKe 1 1 1\n");
  const Scene s = load_scene(p);
  EXPECT_EQ(s.polygons.size(), 2u);
  std::string all;
  for (const std::string& w : s.warnings) all += w + "\n";
  EXPECT_NE(all.find("1 non-planar polygon(s) split into triangles, first: line 9"), std::string::npos) << all;
  EXPECT_NE(all.find("1 zero-area polygon(s) dropped, first: line 10"), std::string::npos) << all;
}

struct Bad {
  const char* name;
  std::string text;
  const char* message;
};

TEST(ObjScene, BadInputsGiveOneLineErrorsWithLineNumbers) {
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  const std::vector<Bad> cases = {
      {"short vertex", "v 0 0 0\nv 1 0\n", "line 2: 'v' needs 3 numbers"},
      {"bad number", "v 0 0 0\nv 1 x 0\n", "line 2: 'v': 'x' is not a number"},
      {"nan vertex", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", "line 2: vertex coordinate is not finite"},
      {"inf vertex", "v 0 0 inf\n", "line 1: vertex coordinate is not finite"},
      {"face index", tri + "f 1 2 4\n", "line 4: face refers to vertex 4 but only 3 are defined"},
      {"face token", tri + "f 1 2 x\n", "line 4: bad face vertex index 'x'"},
      {"zero index", tri + "f 0 1 2\n", "line 4: bad face vertex index '0'"},
      {"two vertices", tri + "f 1 2\n", "line 4: face with fewer than 3 vertices (2)"},
      {"normal index", tri + "f 1//1 2//1 3//1\n", "line 4: face refers to normal 1"},
      {"binary", std::string("v 0 0 0\n\0\x01\x02", 11), "line 2: binary data"},
      {"no emitters", tri + "f 1 2 3\n", "the scene has no emitters"},
      {"no polygons", "", "the scene has no polygons"},
  };
  for (const Bad& c : cases) {
    const std::string path = write("bad.obj", c.text);
    const std::string m = error_of(path);
    EXPECT_EQ(m.rfind(path + ": ", 0), 0u) << c.name << ": " << m;
    EXPECT_NE(m.find(c.message), std::string::npos) << c.name << ": " << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << c.name << ": " << m;
  }
  const std::string missing = (io_test::scratch_dir() / "no-such.obj").string();
  EXPECT_EQ(error_of(missing), missing + ": cannot open: no such file");
}

TEST(ObjScene, PeerModelsLoad) {
  const fs::path dir = shared() / "peer-models";
  if (!fs::exists(dir)) GTEST_SKIP() << dir << " absent";
  int n = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".obj") continue;
    ++n;
    const Scene s = load_scene(entry.path().string());
    EXPECT_FALSE(s.emitters.empty()) << entry.path();
    EXPECT_FALSE(s.polygons.empty()) << entry.path();
    const auto violations = scene_invariant_violations(s);
    EXPECT_TRUE(violations.empty()) << entry.path() << ": " << violations[0];
    bool penetrates = false;
    for (const std::string& w : s.warnings) penetrates |= w.find("interpenetrate") != std::string::npos;
    // Exactly penetrating-cube has interpenetrating objects, and it must say so.
    EXPECT_EQ(penetrates, entry.path().stem() == "penetrating-cube") << entry.path();
  }
  EXPECT_GE(n, 11);
}

TEST(ObjScene, SharedInteriorLoads) {
  const fs::path dir = shared() / "interior";
  if (!fs::exists(dir)) GTEST_SKIP() << dir << " absent";
  // The OBJ alone has no lights; the JSON adds two.
  EXPECT_NE(error_of((dir / "interior.obj").string()).find("no emitters"), std::string::npos);
  const Scene s = load_scene((dir / "interior.json").string());
  EXPECT_GT(s.polygons.size(), 4800u);
  EXPECT_EQ(s.emitters.size(), 2u);
  EXPECT_EQ(s.cameras[0].up, Vec3::UnitY());
  EXPECT_TRUE(s.objects[0].two_sided);
  int shared_edges = 0;
  for (const Edge& e : s.edges) shared_edges += e.polygons.size() == 2;
  EXPECT_GT(shared_edges, 9000);
  EXPECT_TRUE(scene_invariant_violations(s).empty());  // welded: the tiled floor and walls share their edges
}

}  // namespace
}  // namespace penumbra
