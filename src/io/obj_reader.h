// Wavefront OBJ + MTL reading, shared by the .obj loader and by JSON scenes that
// include OBJ files. A line-level pre-pass reports malformed lines with their line number (which
// tinyobjloader silently tolerates); tinyobjloader then does the parsing and reads the MTL.
// Faces whose material has a non-zero Ke are emitters (radiance Ke); Kd gives reflectance.
// Each group/object (`g`/`o`) becomes one object per material used in it; a file without
// names is grouped per material.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "geometry/vec.h"
#include "scene/builder.h"

namespace penumbra {

struct ObjFace {
  std::vector<Vec3> vertices;
  std::vector<Vec3> normals;  // per vertex, empty when the file gives none
  int line = 0;               // 0 when unknown
};

struct ObjGroup {
  std::string name;
  std::string material;
  RGB reflectance = RGB::Constant(0.5);
  RGB radiance = RGB::Zero();  // > 0 in some channel: the faces are emitters
  bool emitter() const { return (radiance > 0).any(); }
  std::vector<ObjFace> faces;
};

struct ObjData {
  std::vector<ObjGroup> groups;
  std::vector<std::string> warnings;  // without the file prefix
};

// Throws InputError "PATH: line N: problem" (or "PATH: problem").
ObjData read_obj(const std::string& path);

struct ObjAddOptions {
  std::string name_prefix;                    // "chair/" for objects of an OBJ inside a JSON scene
  const RGB* reflectance_override = nullptr;  // JSON "reflectance" replaces Kd
  bool two_sided = true;
  std::function<Vec3(const Vec3&)> transform;  // identity when empty
  bool mirror = false;                         // the transform reverses orientation
};

// Adds the groups of `data` to `builder` (objects and emitters). `file` names the OBJ in
// messages ("chair.obj: line 12").
void add_obj(SceneBuilder& builder, const ObjData& data, const std::string& file, const ObjAddOptions& options);

}  // namespace penumbra
