// libFuzzer target: the JSON scene reader (io/scene_json.cpp) and the scene builder, including
// objects that load an OBJ file: the input is a JSON scene, optionally followed by a line
// "%%OBJ" and the text of `part.obj` (which a scene may name as {"obj": "part.obj"}).
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "io/scene_loader.h"

using namespace penumbra;

int fuzz_json_one(const uint8_t* data, size_t size) {
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  const size_t cut = in.find("\n%%OBJ\n");
  const std::string json = fuzz::write_file("scene.json", in.substr(0, cut));
  fuzz::write_file("part.obj", cut == std::string_view::npos ? std::string_view() : in.substr(cut + 7));
  fuzz::check_contract([&] { return load_json_scene(json); });
  return 0;
}

#ifndef PENUMBRA_FUZZ_REPLAY
extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return penumbra::fuzz::run_input(data, size, fuzz_json_one);
}
#endif
