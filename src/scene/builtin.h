// Built-in procedural scenes, deterministic: simple, table, desk, desk-chair,
// 2desks, 2desks-2chairs, cornell, office-N.
#pragma once
#include <string>
#include <vector>

#include "scene/scene.h"

namespace penumbra {

struct BuiltinInfo {
  std::string name;
  std::string description;
};
std::vector<BuiltinInfo> builtin_scenes();  // office-N listed once as "office-N"
// name without the "builtin:" prefix; throws InputError for an unknown name.
Scene make_builtin_scene(const std::string& name);

}  // namespace penumbra
