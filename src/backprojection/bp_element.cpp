#include "backprojection/bp_element.h"

namespace penumbra {

std::string scene_line_to_string(int line) {
  if (line >= 0) return "e" + std::to_string(line);
  if (is_plane_trace(line)) return "t" + std::to_string(plane_trace_polygon(line));
  return "?";
}

std::string to_string(const BpElement& e) {
  switch (e.type) {
    case BpElement::Type::EmitterVertex:
      return "V" + std::to_string(e.a);
    case BpElement::Type::EmitterEdgeSceneEdge:
      return "E" + std::to_string(e.a) + "|" + scene_line_to_string(e.b);
    case BpElement::Type::SceneEdgeSceneEdge:
      return scene_line_to_string(e.a) + "|" + scene_line_to_string(e.b);
  }
  return "?";
}

}  // namespace penumbra
