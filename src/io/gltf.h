// glTF 2.0 output of a baked scene (interp/bake.h), written with tinygltf: `.glb` (binary) or
// `.gltf` (JSON with the buffer embedded as a data URI), by extension.
//
//  * One mesh per receiver object: POSITION, NORMAL, COLOR_0 (linear outgoing radiance divided
//    by the scene's `radiance_scale`, so it lies in [0, 1]), UNSIGNED_INT indices; one unlit
//    material (KHR_materials_unlit): what is drawn is the vertex colour, Gouraud-interpolated.
//  * Emitters: one mesh each, emissive (emissiveFactor = radiance / its maximum,
//    KHR_materials_emissive_strength = that maximum / radiance_scale), one-sided like the emitter.
//  * The scene's cameras as perspective cameras (vertical fov; no aspect ratio: the viewport's).
//  * A root node turns the scene's up (the first camera's) onto glTF's +Y.
//  * scenes[0].extras.penumbra: radiance_scale, exposure (what `render -o X.png` applies), up.
#pragma once
#include <string>

#include "interp/bake.h"

namespace tinygltf {
class Model;
}

namespace penumbra {

// The file's bytes: binary glTF (.glb) or JSON with the buffer as a data URI.
std::string to_gltf(const BakedScene& baked, bool binary);
// Throws InputError naming the path for an unknown extension or a failed write.
void write_gltf(const BakedScene& baked, const std::string& path);
// Throws the same InputError for an extension other than .glb / .gltf, before any work.
void check_gltf_path(const std::string& path);
// Whether `path` names the binary form (.glb, any case).
bool gltf_is_binary(const std::string& path);
// Reads a .glb / .gltf with tinygltf (tests: the bake read back); false with *err on failure.
bool read_gltf(const std::string& path, tinygltf::Model* model, std::string* err);

}  // namespace penumbra
