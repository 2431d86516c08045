// The bake written as glTF (io/gltf.h) and read back with tinygltf: one mesh per receiver object
// plus one per emitter, the scene's cameras, and vertex colours (COLOR_0 x radiance_scale) equal
// to the interpolants at the vertices, with two emitters; the bake's triangles follow
// --max-error; bad output paths exit 2 naming the file.
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>
#include <gtest/gtest.h>

#include <cstring>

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
    for (size_t t = 0; t < idx.size() / 3; t += 7) {
      const PolygonId poly = bm->polygon[t];
      Vec3 v[3];
      for (int k = 0; k < 3; ++k) v[k] = Vec3(pos[3 * idx[3 * t + k]], pos[3 * idx[3 * t + k] + 1], pos[3 * idx[3 * t + k] + 2]);
      const Vec3 centre = (v[0] + v[1] + v[2]) / 3.0;
      for (int k = 0; k < 3; ++k) {
        const uint32_t i = idx[3 * t + k];
        const Vec3 n(nrm[3 * i], nrm[3 * i + 1], nrm[3 * i + 2]);
        // The vertex, nudged into its own triangle (so into the domain that gave it its value,
        // beyond the rounding of float positions) and back onto the polygon's plane. Domains
        // of neighbouring faces need not agree at a shared vertex where the mesh is incomplete.
        Vec3 P = v[k] + 1e-3 * (centre - v[k]);
        const Polygon& pg = scene.polygons[poly];
        P -= (pg.normal.dot(P) - pg.offset) * pg.normal;
        const RGB want = scene.objects[pg.object].reflectance * ir.interpolants.irradiance(poly, P, n) / M_PI;
        const RGB got = RGB(col[3 * i], col[3 * i + 1], col[3 * i + 2]) * scale;
        EXPECT_LE((got - want).abs().maxCoeff(), 1e-3 * scale)
            << mesh.name << " polygon " << poly << " got " << got.transpose() << " want " << want.transpose();
        ++checked;
        int lit = 0;
        for (EmitterId e = 0; e < 2; ++e) {
          const ReceiverRecord* r = ir.mesh.dm.find(poly, e);
          lit += r && r->normal.dot(n) > 0 && ir.interpolants.of(*r).factor(r->mesh->frame().to_2d(P)) > 0;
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

}  // namespace
}  // namespace penumbra
