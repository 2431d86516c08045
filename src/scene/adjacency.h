// Scene connectivity: for each vertex, its incident edges and polygons (the support and
// silhouette tests of the event surfaces, §3.2, and the incremental backprojection, §4.1).
#pragma once
#include <vector>

#include "scene/scene.h"

namespace penumbra {

struct SceneAdjacency {
  std::vector<std::vector<EdgeId>> vertex_edges;
  std::vector<std::vector<PolygonId>> vertex_polygons;
  explicit SceneAdjacency(const Scene& scene);
};

}  // namespace penumbra
