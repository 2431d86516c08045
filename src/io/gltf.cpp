#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include "io/gltf.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <sstream>

#include "io/output_file.h"
#include "scene/error.h"

namespace penumbra {
namespace {

using tinygltf::Value;

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && std::equal(suffix.rbegin(), suffix.rend(), s.rbegin(),
                                                 [](char a, char b) { return std::tolower(a) == std::tolower(b); });
}

// Appends raw bytes to buffer 0 (4-byte aligned) as a new buffer view; returns its index.
int add_view(tinygltf::Model& m, const void* data, size_t bytes, int target) {
  auto& buf = m.buffers[0].data;
  while (buf.size() % 4) buf.push_back(0);
  tinygltf::BufferView v;
  v.buffer = 0;
  v.byteOffset = buf.size();
  v.byteLength = bytes;
  v.target = target;
  const auto* p = static_cast<const unsigned char*>(data);
  buf.insert(buf.end(), p, p + bytes);
  m.bufferViews.push_back(v);
  return int(m.bufferViews.size()) - 1;
}

int add_vec3(tinygltf::Model& m, const std::vector<std::array<float, 3>>& v, bool bounds) {
  tinygltf::Accessor a;
  a.bufferView = add_view(m, v.data(), v.size() * sizeof(v[0]), TINYGLTF_TARGET_ARRAY_BUFFER);
  a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  a.type = TINYGLTF_TYPE_VEC3;
  a.count = v.size();
  if (bounds) {  // required for POSITION
    a.minValues = {INFINITY, INFINITY, INFINITY};
    a.maxValues = {-INFINITY, -INFINITY, -INFINITY};
    for (const auto& p : v)
      for (int k = 0; k < 3; ++k)
        a.minValues[k] = std::min(a.minValues[k], double(p[k])),
        a.maxValues[k] = std::max(a.maxValues[k], double(p[k]));
  }
  m.accessors.push_back(a);
  return int(m.accessors.size()) - 1;
}

int add_indices(tinygltf::Model& m, const std::vector<uint32_t>& idx) {
  tinygltf::Accessor a;
  a.bufferView = add_view(m, idx.data(), idx.size() * sizeof(uint32_t), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  a.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
  a.type = TINYGLTF_TYPE_SCALAR;
  a.count = idx.size();
  m.accessors.push_back(a);
  return int(m.accessors.size()) - 1;
}

// A mesh of one triangle primitive and its node under root.
void add_mesh_node(tinygltf::Model& m, tinygltf::Node& root, const std::string& mesh_name, const std::string& node_name,
                   tinygltf::Primitive p) {
  p.mode = TINYGLTF_MODE_TRIANGLES;
  tinygltf::Mesh mesh;
  mesh.name = mesh_name;
  mesh.primitives.push_back(std::move(p));
  m.meshes.push_back(std::move(mesh));
  tinygltf::Node n;
  n.name = node_name;
  n.mesh = int(m.meshes.size()) - 1;
  m.nodes.push_back(std::move(n));
  root.children.push_back(int(m.nodes.size()) - 1);
}

Value vec3_value(const Vec3& v) { return Value(Value::Array{Value(v.x()), Value(v.y()), Value(v.z())}); }

// Rotation taking `up` onto +Y (the shortest one; a half turn about X when up is -Y).
Eigen::Quaterniond up_to_y(const Vec3& up) {
  Eigen::Quaterniond q;
  q.setFromTwoVectors(up.normalized(), Vec3::UnitY());
  return q;
}

}  // namespace

void check_gltf_path(const std::string& path) {
  if (!ends_with(path, ".glb") && !ends_with(path, ".gltf"))
    throw InputError(path + ": unknown output format (use .glb or .gltf)");
}

bool gltf_is_binary(const std::string& path) { return ends_with(path, ".glb"); }

std::string to_gltf(const BakedScene& baked, bool binary) {
  tinygltf::Model m;
  m.asset.version = "2.0";
  m.asset.generator = "penumbra bake";
  m.buffers.resize(1);
  m.extensionsUsed = {"KHR_materials_unlit", "KHR_materials_emissive_strength"};

  tinygltf::Material lit;
  lit.name = "baked-radiance";
  lit.pbrMetallicRoughness.baseColorFactor = {1, 1, 1, 1};
  lit.pbrMetallicRoughness.metallicFactor = 0;
  lit.pbrMetallicRoughness.roughnessFactor = 1;
  lit.extensions["KHR_materials_unlit"] = Value(Value::Object{});
  m.materials.push_back(lit);

  tinygltf::Scene scene;
  scene.name = "penumbra";
  tinygltf::Node root;
  root.name = "scene-up-to-y";
  const Eigen::Quaterniond r = up_to_y(baked.up);
  root.rotation = {r.x(), r.y(), r.z(), r.w()};

  const float inv_scale = float(1.0 / baked.radiance_scale);
  for (const BakedMesh& bm : baked.meshes) {
    if (bm.indices.empty()) continue;
    std::vector<std::array<float, 3>> colours = bm.colours;
    for (auto& c : colours)
      for (float& x : c) x = std::clamp(x * inv_scale, 0.0f, 1.0f);
    tinygltf::Primitive p;
    p.attributes["POSITION"] = add_vec3(m, bm.positions, true);
    p.attributes["NORMAL"] = add_vec3(m, bm.normals, false);
    p.attributes["COLOR_0"] = add_vec3(m, colours, false);
    p.indices = add_indices(m, bm.indices);
    p.material = 0;
    add_mesh_node(m, root, bm.name, bm.name, p);
  }
  for (const BakedEmitter& e : baked.emitters) {
    if (e.positions.empty()) continue;
    const double peak = std::max(1e-30, e.radiance.maxCoeff());
    tinygltf::Material mat;
    mat.name = e.name;
    mat.pbrMetallicRoughness.baseColorFactor = {0, 0, 0, 1};
    mat.pbrMetallicRoughness.metallicFactor = 0;
    mat.pbrMetallicRoughness.roughnessFactor = 1;
    mat.emissiveFactor = {e.radiance[0] / peak, e.radiance[1] / peak, e.radiance[2] / peak};
    // In the units of COLOR_0 (radiance / radiance_scale), so one exposure serves both.
    mat.extensions["KHR_materials_emissive_strength"] =
        Value(Value::Object{{"emissiveStrength", Value(peak / baked.radiance_scale)}});
    m.materials.push_back(mat);
    tinygltf::Primitive p;
    p.attributes["POSITION"] = add_vec3(m, e.positions, true);
    p.attributes["NORMAL"] =
        add_vec3(m,
                 std::vector<std::array<float, 3>>(e.positions.size(),
                                                   {float(e.normal.x()), float(e.normal.y()), float(e.normal.z())}),
                 false);
    p.material = int(m.materials.size()) - 1;
    add_mesh_node(m, root, e.name, "emitter:" + e.name, p);
  }
  for (const Camera& c : baked.cameras) {
    tinygltf::Camera cam;
    cam.type = "perspective";
    cam.name = c.name;
    cam.perspective.yfov = c.fov_deg * M_PI / 180.0;
    cam.perspective.znear = 1e-3 * baked.extent;
    cam.perspective.zfar = 10 * baked.extent;
    m.cameras.push_back(cam);
    // glTF cameras look along -Z with +Y up: columns (right, up, -forward), as render/camera.
    const Vec3 fwd = (c.target - c.eye).normalized();
    Vec3 up = c.up.normalized();
    if (fwd.cross(up).norm() < 1e-9) up = std::abs(fwd.z()) < 0.9 ? Vec3::UnitZ() : Vec3::UnitY();
    const Vec3 right = fwd.cross(up).normalized(), up2 = right.cross(fwd);
    Eigen::Matrix3d R;
    R.col(0) = right, R.col(1) = up2, R.col(2) = -fwd;
    const Eigen::Quaterniond q(R);
    tinygltf::Node n;
    n.name = "camera:" + c.name;
    n.camera = int(m.cameras.size()) - 1;
    n.translation = {c.eye.x(), c.eye.y(), c.eye.z()};
    n.rotation = {q.x(), q.y(), q.z(), q.w()};
    n.extras = Value(Value::Object{{"target", vec3_value(c.target)}, {"up", vec3_value(c.up)}});
    m.nodes.push_back(n);
    root.children.push_back(int(m.nodes.size()) - 1);
  }
  m.nodes.push_back(root);
  scene.nodes = {int(m.nodes.size()) - 1};
  scene.extras = Value(Value::Object{{"penumbra", Value(Value::Object{{"radiance_scale", Value(baked.radiance_scale)},
                                                                      {"exposure", Value(baked.exposure)},
                                                                      {"up", vec3_value(baked.up)}})}});
  m.scenes.push_back(scene);
  m.defaultScene = 0;
  m.buffers[0].uri.clear();

  tinygltf::TinyGLTF io;
  std::ostringstream out;
  if (!io.WriteGltfSceneToStream(&m, out, !binary, binary)) throw std::runtime_error("glTF serialization failed");
  return out.str();
}

void write_gltf(const BakedScene& baked, const std::string& path) {
  check_gltf_path(path);
  write_output_text(path, to_gltf(baked, gltf_is_binary(path)));  // whole or not at all
}

bool read_gltf(const std::string& path, tinygltf::Model* model, std::string* err) {
  tinygltf::TinyGLTF io;
  std::string warn;
  return ends_with(path, ".glb") ? io.LoadBinaryFromFile(model, err, &warn, path)
                                 : io.LoadASCIIFromFile(model, err, &warn, path);
}

}  // namespace penumbra
