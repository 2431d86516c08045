// libFuzzer target: the Wavefront OBJ + MTL reader and the scene builder behind it
// (io/scene_obj.cpp, scene/builder.cpp). The input is an OBJ file, optionally followed by a
// line "%%MTL" and the text of the MTL file it may name as `mtllib scene.mtl`.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "io/scene_loader.h"

using namespace penumbra;

int fuzz_obj_one(const uint8_t* data, size_t size) {
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  const size_t cut = in.find("\n%%MTL\n");
  const std::string obj = fuzz::write_file("scene.obj", in.substr(0, cut));
  fuzz::write_file("scene.mtl", cut == std::string_view::npos ? std::string_view() : in.substr(cut + 7));
  fuzz::check_contract([&] { return load_obj_scene(obj); });
  return 0;
}

#ifndef PENUMBRA_FUZZ_REPLAY
extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return penumbra::fuzz::run_input(data, size, fuzz_obj_one);
}
#endif
