// Shared by the face-backprojection tests: hand scenes whose events are all emitter EV (no plane
// of a blocker face cuts the light, no two edges parallel), meshing, and per-face comparison.
#pragma once
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <tuple>

#include "accel/ray_tracer.h"
#include "backprojection/classify.h"
#include "backprojection/explicit.h"
#include "backprojection/face_backprojection.h"
#include "backprojection/incremental.h"
#include "backprojection/verifier.h"
#include "events/discontinuity_mesh.h"
#include "scene/builder.h"
#include "scene/builtin.h"

namespace penumbra::testing {

// Point rotated by angle a (radians) about the vertical axis through (cx, cy).
inline Vec3 rot_z(const Vec3& p, double cx, double cy, double a) {
  const double x = p.x() - cx, y = p.y() - cy;
  return {cx + std::cos(a) * x - std::sin(a) * y, cy + std::sin(a) * x + std::cos(a) * y, p.z()};
}

// Floor z = 0 over [-6, 7]^2, square light [0, 1]^2 at z = 2 facing down.
inline SceneBuilder floor_and_square_light(const std::string& name) {
  SceneBuilder b(name);
  const ObjectId floor = b.add_object("floor", RGB::Constant(0.8), false);
  b.add_polygon(floor, {{-6, -6, 0}, {7, -6, 0}, {7, 7, 0}, {-6, 7, 0}}, "floor");
  b.add_emitter("light", {{0, 0, 2}, {0, 1, 2}, {1, 1, 2}, {1, 0, 2}}, RGB::Constant(10), "light");
  return b;
}

// A horizontal square plate of half-width h at height z, rotated by `angle` about the light's
// axis: one-sided, facing up. Small plates (h < 0.25 at z = 1) fit inside the light's
// projection, so their shadows go through every configuration: corner cut, notch, hole, splice.
inline Scene rotated_plate_scene(double h, double z, double angle) {
  SceneBuilder b = floor_and_square_light("test:rotated-plate");
  const ObjectId o = b.add_object("plate", RGB::Constant(0.5), false);
  std::vector<Vec3> q = {{0.5 - h, 0.5 - h, z}, {0.5 + h, 0.5 - h, z}, {0.5 + h, 0.5 + h, z}, {0.5 - h, 0.5 + h, z}};
  for (Vec3& p : q) p = rot_z(p, 0.5, 0.5, angle);
  b.add_polygon(o, q, "plate");
  return b.build();
}

// A convex plate tilted 20 degrees about an oblique axis; its plane meets z = 2 far from the light.
inline Scene tilted_plate_scene() {
  SceneBuilder b = floor_and_square_light("test:tilted-plate");
  const ObjectId o = b.add_object("plate", RGB::Constant(0.5), false);
  const double t = std::tan(20.0 * M_PI / 180.0);
  std::vector<Vec3> q;
  const double r = 0.35;
  for (int i = 0; i < 5; ++i) {  // a pentagon, rotated so no edge is parallel to a light edge
    const double a = 0.3 + 2 * M_PI * i / 5;
    const double x = 0.5 + r * std::cos(a), y = 0.45 + r * std::sin(a);
    q.push_back({x, y, 1.0 + t * (0.8 * (y - 0.45) + 0.6 * (x - 0.5))});
  }
  b.add_polygon(o, q, "plate");
  return b.build();
}

// A closed box floating over the floor, rotated 25 degrees about z, whose footprint holds the
// light's (no side plane cuts the light).
inline Scene floating_box_scene() {
  SceneBuilder b = floor_and_square_light("test:floating-box");
  const ObjectId o = b.add_object("box", RGB::Constant(0.5), false);
  Vec3 c[8];
  const double h = 0.8;
  for (int i = 0; i < 8; ++i) {
    const Vec3 p(0.5 + ((i & 1) ? h : -h), 0.5 + ((i & 2) ? h : -h), (i & 4) ? 1.0 : 0.6);
    c[i] = rot_z(p, 0.5, 0.5, 25.0 * M_PI / 180.0);
  }
  b.add_hexahedron(o, c, "box");
  return b.build();
}

struct MeshedScene {
  Scene scene;
  std::unique_ptr<RayTracer> tracer;
  DiscontinuityMesh dm;
  MeshingStats mesh_stats;
};

inline std::unique_ptr<MeshedScene> mesh_it(Scene scene, const MeshingOptions& o) {
  auto m = std::make_unique<MeshedScene>();
  m->scene = std::move(scene);
  m->tracer = std::make_unique<RayTracer>(m->scene);
  m->dm = build_discontinuity_mesh(m->scene, o, &m->mesh_stats);
  return m;
}

inline std::unique_ptr<MeshedScene> mesh_it(Scene scene) {
  MeshingOptions o;
  o.threads = 1;
  return mesh_it(std::move(scene), o);
}

// The verifier on the lists `method` computes, one thread. `grid` > 0 also checks an N x N grid
// per receiver (of `polygon` only, when >= 0): each grid point's lists against the explicit ones
// there (the oracle).
inline VerifyReport verify_lists(MeshedScene& m, BpMethod method, int grid, PolygonId polygon) {
  const MeshBackprojections bps = compute_backprojections(m.dm, *m.tracer, method, 1, nullptr);
  VerifyOptions vo;
  vo.points_per_face = 4;
  vo.threads = 1;
  vo.grid = grid;
  vo.polygon = polygon;
  return verify_backprojections(m.dm, bps, *m.tracer, vo);
}

// Per-face explicit backprojections: the mesh's completeness alone, without the incremental
// update rules.
inline VerifyReport verify_explicit(MeshedScene& m, int grid = 0, PolygonId polygon = -1) {
  return verify_lists(m, BpMethod::Explicit, grid, polygon);
}

// The incremental lists (the traversal's).
inline VerifyReport verify_incremental(MeshedScene& m, int grid = 0, PolygonId polygon = -1) {
  return verify_lists(m, BpMethod::Incremental, grid, polygon);
}

// One line per face with wrong grid points, with its stored and explicit lists.
inline std::string describe_grid_wrong(const VerifyReport& r) {
  std::string s;
  for (const GridWrongFace& g : r.grid_wrong)
    s += "\n  receiver " + std::to_string(g.polygon) + " face " + std::to_string(g.face) + ": " +
         std::to_string(g.wrong_points) + " / " + std::to_string(g.points) + "\n    stored:   " + g.stored +
         "\n    explicit: " + g.expected;
  return s;
}

// Faces whose incremental lists are incomplete where their explicit ones are complete (the update
// rules lost something), each reported; `fallbacks` gets the traversal's explicit fallbacks.
// Receivers where the mesh itself lacks an event (some explicit lists incomplete) are left out:
// there the incremental lists carry the missing event into the neighbours.
inline long faces_lost_by_incremental(MeshedScene& m, long* fallbacks = nullptr) {
  BackprojectionStats st;
  const MeshBackprojections inc = compute_backprojections(m.dm, *m.tracer, BpMethod::Incremental, 1, &st);
  VerifyOptions o;
  o.points_per_face = 4;
  o.threads = 1;
  const VerifyReport ri = verify_backprojections(m.dm, inc, *m.tracer, o);
  const VerifyReport re = verify_explicit(m);
  std::set<std::pair<int, int>> lacking;  // receiver polygon, emitter
  for (const IncompleteFace& f : re.incomplete) lacking.insert({f.polygon, f.emitter});
  long lost = 0;
  for (const IncompleteFace& f : ri.incomplete)
    if (!lacking.count({f.polygon, f.emitter})) {
      ++lost;
      std::printf("    lost: receiver %d face %d: incremental %s, explicit %s\n", f.polygon, f.face, f.stored.c_str(),
                  f.expected.c_str());
    }
  if (fallbacks) *fallbacks = st.fallbacks;
  return lost;
}

// Calls f(edge, halfedge, face, neighbour) for every edge of `mesh` between two different
// bounded faces (the edges a traversal crosses).
template <class F>
void for_each_interior_edge(const ReceiverMesh& mesh, F&& f) {
  for (int e = 0; e < mesh.num_edges(); ++e) {
    const HalfedgeHandle h = mesh.halfedge(EdgeHandle(e));
    const FaceHandle fa = mesh.face(h), fb = mesh.neighbour(h);
    if (fa == fb || fa == mesh.unbounded_face() || fb == mesh.unbounded_face()) continue;
    f(EdgeHandle(e), h, fa, fb);
  }
}

// The generator types of an edge, "+"-joined (polygon boundaries left out).
inline std::string generator_kind(const GeneratorList& gens) {
  std::string s;
  for (const Generator& g : gens) {
    if (g.type == SurfaceType::PolygonBoundary) continue;
    if (!s.empty()) s += "+";
    s += std::string(to_string(g.type));
    if (g.type == SurfaceType::NonEmitterEV && g.ids[2] >= 0) s += "(face)";
  }
  return s;
}

// Every crossing of an interior edge between two faces whose explicit lists are complete (the
// verifier on per-face explicit lists), in both directions, from the explicit lists of one side
// against the explicit lists of the other (the oracle). An accepted result that differs from them
// is "caught" when the shadow rays of the traversal refuse it, else WRONG: the traversal would
// carry it on.
struct CrossingTally {
  long crossings = 0, wrong = 0, ok = 0;
  std::map<std::string, long> by_kind;        // "kind: outcome" -> count
  std::map<std::string, std::string> sample;  // one example each
  std::map<std::string, long> ok_rules;       // splice names of the crossings that gave the oracle's lists
  // How many ok crossings used the splice named `tag` (its names contain it).
  long ok_using(const std::string& tag) const {
    long k = 0;
    for (auto& [rule, n] : ok_rules) k += rule.find(tag) != std::string::npos ? n : 0;
    return k;
  }
  void print(const std::string& name) const {
    std::printf("[ report   ] %s: %ld crossings, %ld ok, %ld WRONG\n", name.c_str(), crossings, ok, wrong);
    std::string used;
    for (auto& [k, v] : ok_rules) used += " [" + k + "] x" + std::to_string(v);
    std::printf("    rules of the ok crossings:%s\n", used.c_str());
    for (auto& [k, v] : by_kind)
      if (k.find(": ok") == std::string::npos)
        std::printf("    %6ld  %s\n            e.g. %s\n", v, k.c_str(), sample.at(k).c_str());
  }
};

// The two lists bound the same visible region at q, whatever the names of coincident lines (the
// verifier's comparison): seen from a receiver's own plane every edge in that plane projects onto
// one line, and which of them the explicit computation names at each end of a boundary piece there
// depends on the rounding of q.
inline bool same_region_at(const Scene& scene, const FaceBackprojection& a, const FaceBackprojection& b,
                           const Vec3& q) {
  const BackprojectionEvaluator ev(scene);
  const Emitter& em = scene.emitters[a.emitter];
  double size = 0;
  for (const Vec3& v : em.vertices) size = std::max(size, (v - em.vertices[0]).norm());
  return a.emitter == b.emitter && same_visible_region(ev.instance(a, q), ev.instance(b, q), 1e-9 * size);
}

// Only the receivers of `polygon` (when >= 0), only the edges whose generators `pick` accepts
// (when given).
inline CrossingTally cross_every_edge(MeshedScene& m, PolygonId polygon = -1,
                                      const std::function<bool(const GeneratorList&)>& pick = {}) {
  const VerifyReport rep = verify_explicit(m, 0, polygon);
  std::set<std::tuple<int, int, int>> incomplete;
  for (const IncompleteFace& f : rep.incomplete) incomplete.insert({f.polygon, f.emitter, f.face});
  const SceneAdjacency adj(m.scene);
  const IncrementalUpdater up(m.scene, adj, m.tracer.get());
  const ExplicitBackprojector ex(m.scene, *m.tracer);
  CrossingTally t;
  for (const ReceiverRecord& rec : m.dm.receivers()) {
    if (polygon >= 0 && rec.polygon != polygon) continue;
    const ReceiverMesh& mesh = *rec.mesh;
    std::vector<std::optional<FaceBackprojection>> lists(mesh.num_faces());
    std::vector<Vec3> q(mesh.num_faces());
    auto lists_at = [&](FaceHandle f) -> const FaceBackprojection& {
      if (!lists[f.i]) {
        q[f.i] = mesh.frame().to_3d(mesh.interior_point(f));
        lists[f.i] = lists_of(ex.compute(rec.emitter, q[f.i]));
      }
      return *lists[f.i];
    };
    const Emitter& em = m.scene.emitters[rec.emitter];
    for_each_interior_edge(mesh, [&](EdgeHandle e, HalfedgeHandle, FaceHandle fa, FaceHandle fb) {
      if (incomplete.count({rec.polygon, rec.emitter, fa.i}) || incomplete.count({rec.polygon, rec.emitter, fb.i}))
        return;
      const GeneratorList& gens = mesh.generators(e);
      if (pick && !pick(gens)) return;
      for (const Generator& g : gens)
        if (g.type == SurfaceType::EmitterPlane) return;
      const FaceBackprojection &la = lists_at(fa), &lb = lists_at(fb);
      if (!(em.normal.dot(q[fa.i] - em.vertices[0]) > 0) || !(em.normal.dot(q[fb.i] - em.vertices[0]) > 0)) return;
      const std::string kind = generator_kind(gens);
      for (int dir = 0; dir < 2; ++dir) {
        const FaceBackprojection& from = dir ? lb : la;
        const FaceBackprojection& want = dir ? la : lb;
        const Vec3 &qf = dir ? q[fb.i] : q[fa.i], &qt = dir ? q[fa.i] : q[fb.i];
        FaceBackprojection out;
        std::string rule;
        const auto r = up.cross(from, gens, qf, qt, out, &rule, &rec.normal);
        std::string outcome;
        switch (r) {
          case IncrementalUpdater::Result::Ok:
            if (out == want || same_region_at(m.scene, out, want, qt)) {
              outcome = "ok";
              ++t.ok;
              ++t.ok_rules[rule];
            } else {
              BpScratch s;
              outcome = up.boundary_seen(out, qt, qt + 1e-7 * m.scene.bounds().extent() * rec.normal, s, &from)
                            ? "WRONG"
                            : "caught";
            }
            break;
          case IncrementalUpdater::Result::D0:
            outcome = "d0";
            break;
          case IncrementalUpdater::Result::NoRule:
            outcome = "no rule";
            break;
          case IncrementalUpdater::Result::Check:
            outcome = "check";
            break;
          case IncrementalUpdater::Result::Multi:
            outcome = "multi";
            break;
        }
        ++t.crossings;
        if (outcome == "WRONG") ++t.wrong;
        const std::string key = kind + ": " + outcome + (outcome == "WRONG" ? " [" + rule + "]" : "");
        if (!t.by_kind[key]++)
          t.sample[key] = "receiver " + std::to_string(rec.polygon) + " edge " + std::to_string(e.i) + " faces " +
                          std::to_string((dir ? fb : fa).i) + "->" + std::to_string((dir ? fa : fb).i) + " q " +
                          std::to_string(qf.x()) + "," + std::to_string(qf.y()) + "," + std::to_string(qf.z()) +
                          " -> " + std::to_string(qt.x()) + "," + std::to_string(qt.y()) + "," +
                          std::to_string(qt.z()) + " rule [" + rule + "] from " + from.text() + " to " + want.text() +
                          " got " + (r == IncrementalUpdater::Result::Ok ? out.text() : "-");
      }
    });
  }
  return t;
}

}  // namespace penumbra::testing
