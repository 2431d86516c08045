#include "scene/adjacency.h"

namespace penumbra {

SceneAdjacency::SceneAdjacency(const Scene& scene)
    : vertex_edges(scene.vertices.size()), vertex_polygons(scene.vertices.size()) {
  for (EdgeId e = 0; e < EdgeId(scene.edges.size()); ++e) {
    vertex_edges[scene.edges[e].v0].push_back(e);
    vertex_edges[scene.edges[e].v1].push_back(e);
  }
  for (PolygonId f = 0; f < PolygonId(scene.polygons.size()); ++f)
    for (VertexId v : scene.polygons[f].vertices) vertex_polygons[v].push_back(f);
}

}  // namespace penumbra
