// Shared by the robustness tests: scenes moved by a similarity (uniform scale, rotation,
// translation), meshed with backprojections, and summarized by what must not change — per
// receiver, the faces' classes and backprojection lists (which name scene features by id).
#pragma once
#include <Eigen/Geometry>

#include <map>
#include <memory>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "accel/ray_tracer.h"
#include "backprojection/classify.h"
#include "backprojection/incremental.h"
#include "backprojection/verifier.h"
#include "events/discontinuity_mesh.h"
#include "scene/builder.h"

namespace penumbra::testing {

// The scene rebuilt with every point mapped by xf (a similarity). Objects, polygons and emitters
// are added in the same order, so every id is the same as in `s`.
inline Scene transformed_scene(const Scene& s, const Eigen::Affine3d& xf) {
  SceneBuilder b(s.source + " (moved)");
  b.set_check_interpenetration(false);
  for (size_t o = 0; o < s.objects.size(); ++o) {
    const Object& ob = s.objects[o];
    b.add_object(ob.name, ob.reflectance, ob.two_sided);
    for (PolygonId p : ob.polygons) {
      std::vector<Vec3> v;
      for (VertexId id : s.polygons[p].vertices) v.push_back(xf * s.vertices[id]);
      b.add_polygon(ObjectId(o), v, "polygon " + std::to_string(p));
    }
  }
  for (const Emitter& e : s.emitters) {
    std::vector<Vec3> v;
    for (const Vec3& p : e.vertices) v.push_back(xf * p);
    b.add_emitter(e.name, v, e.radiance, e.name);
  }
  return b.build();
}

struct Meshed {
  Scene scene;
  std::unique_ptr<RayTracer> tracer;
  DiscontinuityMesh dm;
  MeshBackprojections bps;
  MeshingStats stats;
  BackprojectionStats bp_stats;  // with the face classes read from the backprojections
};

inline std::unique_ptr<Meshed> mesh_with_backprojections(Scene scene, BpMethod method = BpMethod::Explicit) {
  auto m = std::make_unique<Meshed>();
  m->scene = std::move(scene);
  m->tracer = std::make_unique<RayTracer>(m->scene);
  MeshingOptions o;
  o.threads = 1;
  m->dm = build_discontinuity_mesh(m->scene, o, &m->stats);
  m->bps = compute_backprojections(m->dm, *m->tracer, method, 1, &m->bp_stats);
  return m;
}

// Per (polygon, emitter): the sorted list of "class: backprojection lists" over its faces. A
// face the verifier finds incomplete (its events are not all computed yet: non-emitter EV, EEE)
// is listed as "class: incomplete": its lists are those of its interior point, which any
// rounding may move across the missing event, so only the fact that it is incomplete must match.
using MeshSummary = std::map<std::pair<PolygonId, EmitterId>, std::vector<std::string>>;

inline VerifyReport verify_mesh(const Meshed& m, int points_per_face = 2) {
  VerifyOptions vo;
  vo.points_per_face = points_per_face;
  vo.threads = 1;
  return verify_backprojections(m.dm, m.bps, *m.tracer, vo);
}

// With lists = false only the classes are listed (scenes with incomplete faces: which faces the
// verifier's sample points catch is not itself invariant).
inline MeshSummary summarize(const Meshed& m, const VerifyReport& report, bool lists = true) {
  std::set<std::tuple<PolygonId, EmitterId, int>> incomplete;
  for (const IncompleteFace& f : report.incomplete) incomplete.insert({f.polygon, f.emitter, f.face});
  MeshSummary out;
  static const char* cls[] = {"unknown", "light", "penumbra", "umbra"};
  for (const ReceiverRecord& r : m.dm.receivers()) {
    std::vector<std::string>& faces = out[{r.polygon, r.emitter}];
    for (FaceHandle f : r.mesh->bounded_faces()) {
      const FaceBackprojection* bp = m.bps.of(*r.mesh, f);
      const bool bad = incomplete.count({r.polygon, r.emitter, f.i}) > 0;
      std::string text = cls[int(r.mesh->face_class(f))];
      if (lists) text += std::string(": ") + (bad ? "incomplete" : bp ? bp->text() : "-");
      faces.push_back(text);
    }
    std::sort(faces.begin(), faces.end());
  }
  return out;
}

inline long face_count(const MeshSummary& s) {
  long n = 0;
  for (const auto& [k, v] : s) n += long(v.size());
  return n;
}

// What differs between two summaries, for messages ("" when equal).
inline std::string summary_difference(const MeshSummary& a, const MeshSummary& b) {
  std::string d;
  for (const auto& [k, va] : a) {
    auto it = b.find(k);
    if (it == b.end()) {
      d += "receiver " + std::to_string(k.first) + " missing; ";
      continue;
    }
    if (va == it->second) continue;
    d += "receiver " + std::to_string(k.first) + "/" + std::to_string(k.second) + ": " + std::to_string(va.size()) +
         " vs " + std::to_string(it->second.size()) + " faces";
    std::vector<std::string> only_a, only_b;
    std::set_difference(va.begin(), va.end(), it->second.begin(), it->second.end(), std::back_inserter(only_a));
    std::set_difference(it->second.begin(), it->second.end(), va.begin(), va.end(), std::back_inserter(only_b));
    if (!only_a.empty())
      d += " (only before: " + only_a.front() + (only_a.size() > 1 ? " +" + std::to_string(only_a.size() - 1) : "") +
           ")";
    if (!only_b.empty())
      d +=
          " (only after: " + only_b.front() + (only_b.size() > 1 ? " +" + std::to_string(only_b.size() - 1) : "") + ")";
    d += "; ";
  }
  for (const auto& [k, vb] : b)
    if (!a.count(k)) d += "receiver " + std::to_string(k.first) + " new; ";
  return d;
}

}  // namespace penumbra::testing
