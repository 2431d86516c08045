// SCENE argument dispatch: builtin:NAME, *.json, *.obj.
#include "io/scene_loader.h"

#include <algorithm>
#include <cctype>

#include "scene/builtin.h"
#include "scene/error.h"

namespace penumbra {

Scene load_scene(const std::string& spec) {
  const std::string prefix = "builtin:";
  if (spec.rfind(prefix, 0) == 0) return make_builtin_scene(spec.substr(prefix.size()));
  std::string lower = spec;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  auto ends = [&](const std::string& ext) {
    return lower.size() >= ext.size() && lower.compare(lower.size() - ext.size(), ext.size(), ext) == 0;
  };
  if (ends(".json")) return load_json_scene(spec);
  if (ends(".obj")) return load_obj_scene(spec);
  throw InputError(spec + ": unknown scene type (expected a .json or .obj file, or builtin:NAME)");
}

}  // namespace penumbra
