// The incremental update (paper §4.1) across every mesh edge of the builtin scenes against the
// explicit backprojection (the oracle) on both sides: wherever the explicit lists of both faces
// are complete (the verifier on per-face explicit lists), the crossing from either side must
// give the other side's explicit lists.
#include <gtest/gtest.h>

#include <cstdlib>
#include <map>
#include <set>

#include "backprojection/explicit.h"
#include "backprojection/face_backprojection.h"
#include "backprojection/incremental.h"
#include "face_bp_support.h"

namespace penumbra {
namespace {

std::string generator_kind(const GeneratorList& gens) {
  std::string s;
  for (const Generator& g : gens) {
    if (g.type == SurfaceType::PolygonBoundary) continue;
    if (!s.empty()) s += "+";
    s += std::string(to_string(g.type));
    if (g.type == SurfaceType::NonEmitterEV && g.ids[2] >= 0) s += "(face)";
  }
  return s;
}

struct CrossingTally {
  long crossings = 0, wrong = 0;
  std::map<std::string, long> by_kind;        // "kind: outcome" -> count
  std::map<std::string, std::string> sample;  // one example each
};

CrossingTally cross_every_edge(const testing::MeshedScene& m) {
  const VerifyReport rep = testing::verify_explicit(const_cast<testing::MeshedScene&>(m));
  std::set<std::tuple<int, int, int>> incomplete;
  for (const IncompleteFace& f : rep.incomplete) incomplete.insert({f.polygon, f.emitter, f.face});
  const SceneAdjacency adj(m.scene);
  const IncrementalUpdater up(m.scene, adj, m.tracer.get());
  const ExplicitBackprojector ex(m.scene, *m.tracer);
  CrossingTally t;
  for (const ReceiverRecord& rec : m.dm.receivers()) {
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
    for (int e = 0; e < mesh.num_edges(); ++e) {
      const HalfedgeHandle h = mesh.halfedge(EdgeHandle(e));
      const FaceHandle fa = mesh.face(h), fb = mesh.neighbour(h);
      if (fa == fb || fa == mesh.unbounded_face() || fb == mesh.unbounded_face()) continue;
      if (incomplete.count({rec.polygon, rec.emitter, fa.i}) || incomplete.count({rec.polygon, rec.emitter, fb.i}))
        continue;
      const GeneratorList& gens = mesh.generators(EdgeHandle(e));
      bool plane = false;
      for (const Generator& g : gens) plane |= g.type == SurfaceType::EmitterPlane;
      if (plane) continue;
      const FaceBackprojection &la = lists_at(fa), &lb = lists_at(fb);
      if (!(em.normal.dot(q[fa.i] - em.vertices[0]) > 0) || !(em.normal.dot(q[fb.i] - em.vertices[0]) > 0)) continue;
      const std::string kind = generator_kind(gens);
      for (int dir = 0; dir < 2; ++dir) {
        const FaceBackprojection& from = dir ? lb : la;
        const FaceBackprojection& want = dir ? la : lb;
        const Vec3 &qf = dir ? q[fb.i] : q[fa.i], &qt = dir ? q[fa.i] : q[fb.i];
        FaceBackprojection out;
        std::string rule;
        const auto r = up.cross(from, gens, qf, qt, out, &rule);
        std::string outcome;
        switch (r) {
          case IncrementalUpdater::Result::Ok:
            if (out == want) {
              outcome = "ok";
            } else {
              BpScratch s;
              const Vec3 n = rec.normal;
              outcome = up.boundary_seen(out, qt, qt + 1e-7 * m.scene.bounds().extent() * n, s) ? "WRONG" : "caught";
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
          t.sample[key] = "receiver " + std::to_string(rec.polygon) + " edge " + std::to_string(e) + " faces " +
                          std::to_string((dir ? fb : fa).i) + "->" + std::to_string((dir ? fa : fb).i) + " q " +
                          std::to_string(qf.x()) + "," + std::to_string(qf.y()) + "," + std::to_string(qf.z()) +
                          " -> " + std::to_string(qt.x()) + "," + std::to_string(qt.y()) + "," +
                          std::to_string(qt.z()) + " rule [" + rule + "] from " + from.text() + " to " + want.text() +
                          " got " + (r == IncrementalUpdater::Result::Ok ? out.text() : "-");
      }
    }
  }
  return t;
}

TEST(IncrementalCrossings, BuiltinScenesAgreeWithExplicitOnBothSides) {
  const char* env = std::getenv("PENUMBRA_CROSSING_SCENES");
  std::vector<std::string> scenes = {"table"};
  if (env) {
    scenes.clear();
    std::string s(env);
    for (size_t a = 0; a < s.size();) {
      size_t b = s.find(',', a);
      if (b == std::string::npos) b = s.size();
      scenes.push_back(s.substr(a, b - a));
      a = b + 1;
    }
  }
  for (const std::string& name : scenes) {
    MeshingOptions o;
    o.threads = 1;
    o.eeee = o.eee = true;
    const auto m = testing::mesh_it(make_builtin_scene(name), o);
    const CrossingTally t = cross_every_edge(*m);
    std::printf("[ report   ] %s: %ld crossings, %ld not ok\n", name.c_str(), t.crossings, t.wrong);
    for (auto& [k, v] : t.by_kind)
      if (k.find(": ok") == std::string::npos)
        std::printf("    %6ld  %s\n            e.g. %s\n", v, k.c_str(), t.sample.at(k).c_str());
    EXPECT_EQ(t.wrong, 0) << name;
  }
}

}  // namespace
}  // namespace penumbra
