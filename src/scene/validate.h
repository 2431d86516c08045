// Invariants of a built Scene, checked in tests after every loader and available to
// later stages that transform scenes: ids in range, edges v0 < v1 joining consecutive polygon
// vertices and listing exactly the polygons that use them, edges within one object, unit normals
// and planes through the vertices, areas, object polygon lists, emitters, cameras.
#pragma once
#include <string>
#include <vector>

#include "scene/scene.h"

namespace penumbra {

// Empty when every invariant holds; otherwise one line per violation (at most `limit`).
std::vector<std::string> scene_invariant_violations(const Scene& scene, size_t limit = 20);

}  // namespace penumbra
