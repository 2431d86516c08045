// A backprojection instance (paper §2): the part of one emitter visible from a point P, as
// polygons with holes on the emitter plane, each vertex labelled with its bp-element.
//
// Conventions: outer loops are counter-clockwise about the emitter normal, holes clockwise.
// canonicalize() rotates each loop to start at its smallest element (the lexicographically
// smallest rotation), sorts each polygon's holes and then the polygons by their text; the
// signature is that canonical text, so two instances have the same combinatorics (the same
// cyclic bp lists, the paper's "same backprojection") exactly when their signatures are equal.
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "backprojection/bp_element.h"
#include "geometry/vec.h"
#include "scene/scene.h"

namespace penumbra {

struct BpVertex {
  Vec3 position;  // on the emitter plane
  BpElement element;
};

struct BpLoop {
  std::vector<BpVertex> vertices;
};

struct BpPolygon {
  BpLoop outer;
  std::vector<BpLoop> holes;
};

struct BackprojectionInstance {
  EmitterId emitter = -1;
  std::vector<BpPolygon> polygons;

  // "emitter 0: {(V0 V1 V2 V3) -(e1|e2 e2|e3 e3|e4 e1|e4)}", or "emitter 0: empty" when nothing
  // is visible. Computed from the elements only (positions are ignored), canonical whatever the
  // stored order.
  std::string signature() const;
  bool empty() const { return polygons.empty(); }
  // The whole emitter is visible: one polygon, no hole, the emitter's vertices in order.
  bool full(const Emitter& emitter) const;
};

// Puts the instance in the canonical order described above (positions follow their elements).
void canonicalize(BackprojectionInstance& instance);
bool same_combinatorics(const BackprojectionInstance& a, const BackprojectionInstance& b);

// The unoccluded instance: the emitter itself, vertices labelled V0..Vn-1.
BackprojectionInstance full_instance(EmitterId id, const Emitter& emitter);

// Checks the instance's invariants against the geometry, in double with tolerance `tol`
// (relative to the emitter's size): every vertex on the emitter plane and inside the emitter;
// outer loops counter-clockwise about the emitter normal and holes clockwise; total area at most
// the emitter's; and each bp-element consistent with its position — type 1 at its emitter
// vertex, an emitter edge's vertex on that edge, a scene edge's vertex on the plane through P
// and that edge and inside the wedge from P through the segment (a plane trace's vertex on the
// polygon's plane). Returns "" when all hold, else the first violation.
std::string validate(const BackprojectionInstance& instance, const Scene& scene, const Vec3& P, double tol = 1e-7);

// Eq. 1 over the instance's polygons (each loop horizon-clipped) times the radiance; 0 when P is
// behind or on the emitter plane. `rounding`, when given, gets F's rounding scale added
// (geometry/irradiance.h; F, not times the radiance).
RGB irradiance(const BackprojectionInstance& instance, const Emitter& emitter, const Vec3& P, const Vec3& n,
               double* rounding = nullptr);

// {"emitter": 0, "signature": "...", "polygons": [{"outer": [{"position": [x,y,z],
//   "element": {"type": 2, "a": 1, "b": 17, "text": "E1|e17"}}, ...], "holes": [[...], ...]}]}
nlohmann::json to_json(const BackprojectionInstance& instance);
// Human-readable: emitter name, per polygon and loop the vertices with position and bp-element
// (with the scene edges' endpoint vertices), the signature.
std::string describe(const BackprojectionInstance& instance, const Scene& scene);

}  // namespace penumbra
