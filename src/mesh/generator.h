// Generators of receiver-mesh edges and vertices (§3.1, §3.3.1 of Drettakis & Fiume 1994).
// Every mesh edge is the trace on the receiver of one or more discontinuity surfaces; the edge
// keeps the list of those surfaces (its generators). Coincident surfaces give overlapping edges,
// which merge into one edge whose list is the union. Vertices keep integer tags: the surface ids
// of the curves that meet there (the paper's tags of Fig. 5(a), used to find E_eEE vertices).
#pragma once
#include <algorithm>
#include <array>
#include <compare>
#include <string_view>
#include <vector>

namespace penumbra {

// The kind of discontinuity surface an edge lies on (§2-§3 of the paper).
enum class SurfaceType : unsigned char {
  D0Contact,          // two objects touch (D^0 event)
  EmitterVertexEdge,  // EV wedge: emitter vertex (ids[0]) x scene edge (ids[1])
  EmitterEdgeVertex,  // EV wedge: emitter edge (ids[0]) x scene vertex (ids[1])
  NonEmitterEV,       // scene vertex (ids[0]) x scene edge (ids[1]), plane cuts the emitter
  EeEE,               // emitter edge (ids[0]) x scene edges ids[1], ids[2]   (§3.3.1)
  EEE,                // scene edges ids[0..2]                                 (§3.3.2)
  EmitterPlane,       // the emitter's own plane (ids[0] = emitter): beyond it the emitter is seen from behind
  PolygonBoundary,    // the receiver polygon's own outline (ids[0] = polygon id)
};
inline constexpr int kSurfaceTypeCount = 8;
std::string_view to_string(SurfaceType t);

struct Generator {
  SurfaceType type = SurfaceType::PolygonBoundary;
  int emitter = -1;                    // emitter index (-1: none, e.g. the polygon boundary)
  std::array<int, 3> ids{-1, -1, -1};  // feature ids as listed for `type`
  int surface = -1;                    // wedge / surface id of the caster (-1: none); the vertex tag
  bool maximal = false;                // set by the event stage for maximal EV surfaces (§3.2.1)

  auto operator<=>(const Generator&) const = default;
  bool operator==(const Generator&) const = default;
};

// An edge's generators: sorted and without duplicates, never empty for a live edge.
using GeneratorList = std::vector<Generator>;

// The one mechanism by which generator lists change: union of two sorted lists (merging
// overlapping edges). Splitting an edge copies its list to both parts (see ReceiverMesh).
inline void merge_generators(GeneratorList& into, const GeneratorList& from) {
  GeneratorList out;
  out.reserve(into.size() + from.size());
  std::set_union(into.begin(), into.end(), from.begin(), from.end(), std::back_inserter(out));
  into.swap(out);
}
inline bool generators_canonical(const GeneratorList& g) {
  return !g.empty() && std::adjacent_find(g.begin(), g.end(), [](auto& a, auto& b) { return !(a < b); }) == g.end();
}

}  // namespace penumbra
