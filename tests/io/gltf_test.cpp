// The bake written as glTF (io/gltf.h) and read back with tinygltf: one mesh per receiver object
// plus one per emitter, the scene's cameras, and vertex colours (COLOR_0 x radiance_scale) equal
// to the interpolants at the vertices, with two emitters; the bake's triangles follow
// --max-error; bad output paths exit 2 naming the file.
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <filesystem>
#include <map>

#include "accel/ray_tracer.h"
#include "cli/test_support.h"
#include "interp/bake.h"
#include "io/gltf.h"
#include "io/io_test_support.h"
#include "render/interp_estimator.h"

namespace penumbra {
namespace {

const char* kTwoLights = R"({"objects": [
   {"name": "floor", "polygons": [[[0,0,0],[4,0,0],[4,4,0],[0,4,0]]], "reflectance": 0.8},
   {"name": "crate", "box": {"min": [1.2,1.4,0.5], "max": [2.1,2.2,1.1]}, "reflectance": [0.6, 0.4, 0.2]}],
 "emitters": [{"name": "lamp-a", "polygon": [[1,1,2.9],[1,2,2.9],[2,2,2.9],[2,1,2.9]], "radiance": 10.0},
              {"name": "lamp-b", "polygon": [[2.5,2,2.5],[2.5,3,2.5],[3.2,3,2.5],[3.2,2,2.5]], "radiance": [6.0, 5.0, 3.0]}],
 "cameras": [{"name": "front", "eye": [2,-3,1.5], "target": [2,2,0.5], "up": [0,0,1], "fov_deg": 50},
             {"name": "top", "eye": [2,2,2.4], "target": [2,2,0], "up": [0,1,0], "fov_deg": 70}]})";

template <class T>
std::vector<T> read_accessor(const tinygltf::Model& m, int index) {
  const tinygltf::Accessor& a = m.accessors[index];
  const tinygltf::BufferView& v = m.bufferViews[a.bufferView];
  const size_t n = a.count * (a.type == TINYGLTF_TYPE_VEC3 ? 3 : 1);
  std::vector<T> out(n);
  std::memcpy(out.data(), m.buffers[v.buffer].data.data() + v.byteOffset + a.byteOffset, n * sizeof(T));
  return out;
}

TEST(Gltf, BakeReadBackHasMeshesCamerasAndInterpolantColours) {
  const Scene scene = load_scene(io_test::write_in("gltf", "two-lights.json", kTwoLights));
  ASSERT_EQ(scene.emitters.size(), 2u);
  const RayTracer tracer(scene);
  InterpForRendering ir;
  InterpolantOptions io;
  io.threads = 2;
  ir.build(scene, tracer, BpMethod::Incremental, io);
  BakeStats st;
  BakedScene baked = bake(scene, ir.interpolants, BakeOptions(), &st);
  baked.exposure = 3.5;
  const std::string path = io_test::write_in("gltf", "two-lights.glb", "");
  write_gltf(baked, path);

  tinygltf::Model m;
  std::string err;
  ASSERT_TRUE(read_gltf(path, &m, &err)) << err;
  EXPECT_EQ(m.meshes.size(), 2u + 2u);  // floor, crate, two emitters
  ASSERT_EQ(m.cameras.size(), 2u);
  EXPECT_NEAR(m.cameras[1].perspective.yfov, 70 * M_PI / 180, 1e-12);
  const auto& extras = m.scenes[0].extras.Get("penumbra");
  const double scale = extras.Get("radiance_scale").GetNumberAsDouble();
  EXPECT_DOUBLE_EQ(extras.Get("exposure").GetNumberAsDouble(), 3.5);
  EXPECT_GT(scale, 0);

  long checked = 0, two_lit = 0;
  for (const tinygltf::Mesh& mesh : m.meshes) {
    const tinygltf::Primitive& p = mesh.primitives.at(0);
    if (!p.attributes.count("COLOR_0")) continue;  // emitters
    const auto pos = read_accessor<float>(m, p.attributes.at("POSITION"));
    const auto nrm = read_accessor<float>(m, p.attributes.at("NORMAL"));
    const auto col = read_accessor<float>(m, p.attributes.at("COLOR_0"));
    const auto idx = read_accessor<uint32_t>(m, p.indices);
    const BakedMesh* bm = nullptr;
    for (const BakedMesh& b : baked.meshes)
      if (b.name == mesh.name) bm = &b;
    ASSERT_NE(bm, nullptr);
    ASSERT_EQ(idx.size(), bm->indices.size());
    for (size_t t = 0; t < idx.size() / 3; t += 1) {
      const PolygonId poly = bm->polygon[t];
      Vec3 v[3];
      for (int k = 0; k < 3; ++k)
        v[k] = Vec3(pos[3 * idx[3 * t + k]], pos[3 * idx[3 * t + k] + 1], pos[3 * idx[3 * t + k] + 2]);
      const Vec3 centre = (v[0] + v[1] + v[2]) / 3.0;
      for (int k = 0; k < 3; ++k) {
        const uint32_t i = idx[3 * t + k];
        const Vec3 n(nrm[3 * i], nrm[3 * i + 1], nrm[3 * i + 2]);
        // The vertex, nudged into its own triangle (so into the domain that gave it its value,
        // beyond the rounding of float positions) and back onto the polygon's plane. Domains
        // of neighbouring faces need not agree at a shared vertex where the mesh is incomplete;
        // and where another emitter's interpolant is discontinuous across the triangle's corner
        // (its domains are not the first emitter's), the vertex holds that emitter's value at
        // the corner itself, so either value is the interpolant "there".
        const Polygon& pg = scene.polygons[poly];
        const auto at = [&](Vec3 P) {
          P -= (pg.normal.dot(P) - pg.offset) * pg.normal;
          return RGB(scene.objects[pg.object].reflectance * ir.interpolants.irradiance(poly, P, n) / M_PI);
        };
        const RGB want = at(v[k] + 1e-3 * (centre - v[k])), want_corner = at(v[k]);
        const RGB got = RGB(col[3 * i], col[3 * i + 1], col[3 * i + 2]) * scale;
        EXPECT_LE(std::min((got - want).abs().maxCoeff(), (got - want_corner).abs().maxCoeff()), 1e-3 * scale)
            << mesh.name << " polygon " << poly << " got " << got.transpose() << " want " << want.transpose() << " at "
            << v[k].transpose();
        ++checked;
        int lit = 0;
        for (EmitterId e = 0; e < 2; ++e) {
          const ReceiverRecord* r = ir.mesh.dm.find(poly, e);
          lit += r && r->normal.dot(n) > 0 && ir.interpolants.of(*r).factor(r->mesh->frame().to_2d(v[k])) > 0;
        }
        two_lit += lit == 2;
      }
    }
  }
  EXPECT_GT(checked, 300);
  EXPECT_GT(two_lit, 100);  // vertices lit by both emitters: the sum is baked
}

TEST(Gltf, TrianglesGrowAsMaxErrorShrinks) {
  const Scene scene = load_scene(io_test::write_in("gltf", "two-lights.json", kTwoLights));
  const RayTracer tracer(scene);
  InterpForRendering ir;
  InterpolantOptions io;
  io.threads = 2;
  ir.build(scene, tracer, BpMethod::Incremental, io);
  long last = 0;
  for (double e : {0.05, 0.01, 0.002}) {
    BakeOptions o;
    o.max_error = e;
    const long n = bake(scene, ir.interpolants, o, nullptr).triangles();
    EXPECT_GT(n, last) << "max error " << e;
    last = n;
  }
}

TEST(Gltf, BadOutputPathsExitTwoNamingTheFile) {
  const std::string d = penumbra::testing::temp_dir("bake");
  auto r = penumbra::testing::run_penumbra("bake builtin:simple -o " + d + "/x.obj", d);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("x.obj"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  r = penumbra::testing::run_penumbra("bake builtin:simple -o " + d + "/no-such-dir/x.glb", d);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no-such-dir/x.glb"), std::string::npos) << r.err;
  r = penumbra::testing::run_penumbra("bake builtin:simple -o " + d + "/x.glb --max-error -1", d);
  EXPECT_EQ(r.exit_code, 2);
}

// The baked triangles of every receiving polygon side meet edge to edge (no T-junctions, which
// a rasterizer shows as cracks): each edge, by its float end points, is used by exactly two
// triangles of the side, except edges along the polygon's outline, used once.
void expect_watertight(const Scene& scene, const BakedScene& baked, const std::string& what) {
  const double tol = 1e-6 * scene.bounds().extent();
  long sides = 0, interior = 0;
  for (const BakedMesh& m : baked.meshes)
    for (size_t t0 = 0; t0 < m.triangles();) {
      size_t t1 = t0;
      while (t1 < m.triangles() && m.polygon[t1] == m.polygon[t0] && m.side[t1] == m.side[t0]) ++t1;
      std::map<std::pair<std::array<float, 3>, std::array<float, 3>>, int> uses;
      for (size_t t = t0; t < t1; ++t)
        for (int k = 0; k < 3; ++k) {
          auto a = m.positions[m.indices[3 * t + k]], b = m.positions[m.indices[3 * t + (k + 1) % 3]];
          if (b < a) std::swap(a, b);
          ++uses[{a, b}];
        }
      const Polygon& pg = scene.polygons[m.polygon[t0]];
      const auto on_outline = [&](const Vec3& q) {
        for (size_t i = 0; i < pg.vertices.size(); ++i) {
          const Vec3 a = scene.vertex(pg, int(i)), b = scene.vertex(pg, int((i + 1) % pg.vertices.size()));
          const double u = std::clamp((q - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
          if ((a + u * (b - a) - q).norm() <= tol) return true;
        }
        return false;
      };
      long bad = 0;
      for (const auto& [e, n] : uses) {
        const Vec3 a(e.first[0], e.first[1], e.first[2]), b(e.second[0], e.second[1], e.second[2]);
        const bool outline = on_outline(a) && on_outline(b) && on_outline(0.5 * (a + b));
        if (n == 2 && !outline) ++interior;
        if (!(outline ? n == 1 : n == 2) && ++bad <= 3)
          ADD_FAILURE() << what << ": edge " << a.transpose() << " - " << b.transpose() << " used " << n;
      }
      EXPECT_EQ(bad, 0) << what << ": polygon " << m.polygon[t0] << " side " << int(m.side[t0]) << ": " << bad << " of "
                        << uses.size() << " edges open or overlapping";
      ++sides;
      t0 = t1;
    }
  EXPECT_GT(sides, 0) << what;
  EXPECT_GT(interior, 100) << what;
}

TEST(Gltf, BakedSidesAreWatertight) {
  for (const std::string spec : {"builtin:table", "two-lights"}) {
    const Scene scene =
        spec == "two-lights" ? load_scene(io_test::write_in("gltf", "two-lights.json", kTwoLights)) : load_scene(spec);
    const RayTracer tracer(scene);
    InterpForRendering ir;
    ir.build(scene, tracer, BpMethod::Incremental, InterpolantOptions());
    for (double e : {0.02, 0.005}) {
      BakeOptions o;
      o.max_error = e;
      expect_watertight(scene, bake(scene, ir.interpolants, o, nullptr), spec + " --max-error " + std::to_string(e));
    }
  }
}

// Whole or nothing: an output that fails after the work (a full disk: /dev/full is written in
// place) leaves none of the others behind.
TEST(Gltf, FailedStatsOrHtmlLeavesNoGlb) {
  const std::string d = penumbra::testing::temp_dir("bake-partial");
  for (const std::string extra : {"--stats /dev/full", "--html /dev/full"}) {
    const auto bundle =
        std::filesystem::path(penumbra::testing::penumbra_binary()).parent_path() / "viewer/penumbra-viewer.js";
    if (extra.find("html") != std::string::npos && !std::filesystem::exists(bundle))
      continue;  // --html needs the bundle (checked before the work: a different failure)
    const std::string glb = d + "/x.glb";
    std::filesystem::remove(glb);
    const auto r = penumbra::testing::run_penumbra(
        "bake builtin:simple --spp 1 --width 32 --height 32 -o " + glb + " " + extra, d);
    EXPECT_EQ(r.exit_code, 2) << extra << ": " << r.err;
    EXPECT_NE(r.err.find("/dev/full"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(glb)) << extra;
    for (const auto& f : std::filesystem::directory_iterator(d))
      EXPECT_EQ(f.path().filename().string().find(".partial"), std::string::npos) << f.path();
  }
}

// The bake's parallel loop writes every polygon side into its own slot: the same triangles,
// vertices and colours for any thread count.
TEST(Gltf, BakeIsTheSameForAnyThreadCount) {
  const Scene scene = load_scene(io_test::write_in("gltf", "two-lights.json", kTwoLights));
  const RayTracer tracer(scene);
  InterpForRendering ir;
  ir.build(scene, tracer, BpMethod::Incremental, InterpolantOptions());
  BakeOptions one, two;
  one.threads = 1, two.threads = 2;
  const BakedScene a = bake(scene, ir.interpolants, one, nullptr), b = bake(scene, ir.interpolants, two, nullptr);
  ASSERT_EQ(a.meshes.size(), b.meshes.size());
  for (size_t i = 0; i < a.meshes.size(); ++i) {
    EXPECT_EQ(a.meshes[i].positions, b.meshes[i].positions);
    EXPECT_EQ(a.meshes[i].colours, b.meshes[i].colours);
    EXPECT_EQ(a.meshes[i].indices, b.meshes[i].indices);
  }
  EXPECT_EQ(to_gltf(a, true), to_gltf(b, true));
}

}  // namespace
}  // namespace penumbra
