// E_eEE and non-emitter EEE surfaces (paper §3.3.1, §3.3.2): hand-built scenes whose only events
// beyond EV are of one EEE class — two skew bars over a floor (E_eEE: an emitter edge and one
// edge of each bar), three skew bars between a small light and the floor (non-emitter EEE: one
// edge of each bar). The oracle is the explicit backprojection (the verifier): without the new
// class faces are incomplete, with it every face is complete; every new mesh edge lies on its
// generator's surface (checked by constructing the line through the edge's point that meets the
// two scene edges, independently of the quadric); and the incremental update across each new
// curve (Fig. 9(b), 9(c)) gives the explicit lists on the other side.
#include <gtest/gtest.h>

#include "../backprojection/face_bp_support.h"
#include "backprojection/classify.h"
#include "backprojection/explicit.h"
#include "backprojection/verifier.h"
#include "events/eee_surfaces.h"
#include "io/scene_loader.h"
#include "test_paths.h"

#include <filesystem>

namespace penumbra {
namespace {

void add_bar(SceneBuilder& b, const std::string& name, const Vec3& centre, double angle, double tilt, double length,
             double width) {
  const ObjectId o = b.add_object(name, RGB::Constant(0.5), false);
  std::vector<Vec3> q;
  for (auto [u, v] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
    const double x = 0.5 * length * u, y = 0.5 * width * v;
    q.push_back(Vec3(centre.x() + std::cos(angle) * x - std::sin(angle) * y,
                     centre.y() + std::sin(angle) * x + std::cos(angle) * y, centre.z() + tilt * x));
  }
  b.add_polygon(o, q, name);
}

// Two thin bars, crossing in plan, at two heights, one tilted along its length: their long edges
// are pairwise skew. Two quads have no triple of pairwise skew edges (within a quad, edges are
// adjacent or parallel), so there is no non-emitter EEE event.
Scene two_skew_bars_scene() {
  SceneBuilder b = testing::floor_and_square_light("test:two-skew-bars");
  add_bar(b, "upper", {0.5, 0.45, 1.3}, 0.35, 0.0, 1.6, 0.12);
  add_bar(b, "lower", {0.5, 0.55, 0.8}, 1.75, 0.12, 1.6, 0.12);
  return b.build();
}

// Three thin bars at three heights under a small light, their long edges pairwise skew: the
// lines meeting one edge of each sweep a hyperboloid that cuts the light.
Scene three_skew_bars_scene() {
  SceneBuilder b("test:three-skew-bars");
  const ObjectId floor = b.add_object("floor", RGB::Constant(0.8), false);
  b.add_polygon(floor, {{-6, -6, 0}, {7, -6, 0}, {7, 7, 0}, {-6, 7, 0}}, "floor");
  b.add_emitter("light", {{0.4, 0.4, 2}, {0.4, 0.6, 2}, {0.6, 0.6, 2}, {0.6, 0.4, 2}}, RGB::Constant(10), "light");
  add_bar(b, "a", {0.5, 0.5, 1.5}, 0.0, 0.0, 1.2, 0.03);
  add_bar(b, "b", {0.5, 0.5, 1.2}, 1.05, 0.05, 1.2, 0.03);
  add_bar(b, "c", {0.5, 0.5, 0.9}, 2.1, -0.05, 1.2, 0.03);
  return b.build();
}

std::unique_ptr<testing::MeshedScene> mesh_with(Scene scene, bool eeee, bool eee) {
  MeshingOptions o;
  o.threads = 1;
  o.nonemitter_ev = true;
  o.eeee = eeee;
  o.eee = eee;
  return testing::mesh_it(std::move(scene), o);
}

// The line through x meeting the lines of scene edges e1 and e2 (the planes (x, e1), (x, e2)
// meet in it); true with its direction when it meets both segments' interiors.
bool line_through_edges(const Scene& scene, const Vec3& x, EdgeId e1, EdgeId e2, Vec3* dir, Vec3* on1, Vec3* on2) {
  auto seg = [&](EdgeId e) { return std::pair{scene.vertices[scene.edges[e].v0], scene.vertices[scene.edges[e].v1]}; };
  const auto [a1, b1] = seg(e1);
  const auto [a2, b2] = seg(e2);
  const Vec3 n1 = (a1 - x).cross(b1 - x), n2 = (a2 - x).cross(b2 - x);
  Vec3 d = n1.cross(n2);
  if (d.norm() <= 1e-14 * n1.norm() * n2.norm()) return false;
  d.normalize();
  // Where x + s d meets each line: closest approach parameter on the segment.
  auto meet = [&](const Vec3& a, const Vec3& b, Vec3* on) {
    const Vec3 u = b - a, w = a - x;
    const double A = u.dot(u), B = u.dot(d), D = u.dot(w), E = d.dot(w);
    const double t = (B * E - D) / (A - B * B);
    *on = a + t * u;
    return t > 0 && t < 1;
  };
  *dir = d;
  return meet(a1, b1, on1) && meet(a2, b2, on2);
}

// x lies on the E_eEE surface (E, e1, e2): the line through x meeting e1 and e2 meets E.
bool on_eeee_surface(const Scene& scene, const Emitter& em, int E, EdgeId e1, EdgeId e2, const Vec3& x, double tol) {
  Vec3 d, p1, p2;
  if (!line_through_edges(scene, x, e1, e2, &d, &p1, &p2)) return false;
  const double s = (em.offset - em.normal.dot(x)) / em.normal.dot(d);
  const Vec3 q = x + s * d;  // on the emitter plane
  const Vec3 a = em.vertices[E], b = em.vertices[(E + 1) % em.vertices.size()];
  const double u = (q - a).dot(b - a) / (b - a).squaredNorm();
  return (q - (a + u * (b - a))).norm() <= tol && u > -tol && u < 1 + tol;
}

// x lies on the EEE surface (e1, e2, e3) inside the light: the line through x meeting e1 and e2
// meets e3 and reaches the emitter polygon.
bool on_eee_surface(const Scene& scene, const Emitter& em, const std::array<int, 3>& ids, const Vec3& x, double tol) {
  Vec3 d, p1, p2;
  if (!line_through_edges(scene, x, ids[0], ids[1], &d, &p1, &p2)) return false;
  const Vec3 a = scene.vertices[scene.edges[ids[2]].v0], b = scene.vertices[scene.edges[ids[2]].v1];
  const Vec3 n = d.cross(b - a);
  if (std::abs((a - x).dot(n)) > tol * n.norm()) return false;
  const double s = (em.offset - em.normal.dot(x)) / em.normal.dot(d);
  const Vec3 q = x + s * d;
  const int m = int(em.vertices.size());
  for (int i = 0; i < m; ++i)
    if ((em.vertices[(i + 1) % m] - em.vertices[i]).cross(q - em.vertices[i]).dot(em.normal) < -tol) return false;
  return true;
}

int check_edges_on_surfaces(const testing::MeshedScene& m, SurfaceType type) {
  int checked = 0;
  for (const ReceiverRecord& rec : m.dm.receivers()) {
    const ReceiverMesh& mesh = *rec.mesh;
    const Emitter& em = m.scene.emitters[rec.emitter];
    for (int ei = 0; ei < mesh.num_edges(); ++ei) {
      const Curve& cv = mesh.curve(EdgeHandle(ei));
      for (const Generator& g : mesh.generators(EdgeHandle(ei))) {
        if (g.type != type) continue;
        const Vec3 x = mesh.frame().to_3d(cv.point_at(0.5));
        if (type == SurfaceType::EeEE)
          EXPECT_TRUE(on_eeee_surface(m.scene, em, g.ids[0], g.ids[1], g.ids[2], x, 1e-7))
              << "E" << g.ids[0] << " e" << g.ids[1] << " e" << g.ids[2];
        else
          EXPECT_TRUE(on_eee_surface(m.scene, em, g.ids, x, 1e-7))
              << "e" << g.ids[0] << " e" << g.ids[1] << " e" << g.ids[2];
        ++checked;
      }
    }
  }
  return checked;
}

// Every mesh edge whose only generator is of `type`, crossed both ways from the explicit lists
// just on one side, gives the explicit lists just on the other (Fig. 9(b), 9(c)).
void check_incremental_across(const testing::MeshedScene& m, SurfaceType type, int* crossings, int* agree) {
  const SceneAdjacency adj(m.scene);
  const IncrementalUpdater up(m.scene, adj);
  const ExplicitBackprojector ex(m.scene, *m.tracer);
  for (const ReceiverRecord& rec : m.dm.receivers()) {
    const ReceiverMesh& mesh = *rec.mesh;
    testing::for_each_interior_edge(mesh, [&](EdgeHandle e, HalfedgeHandle h, FaceHandle, FaceHandle) {
      const GeneratorList& gens = mesh.generators(e);
      if (gens.size() != 1 || gens[0].type != type) return;
      const Curve& cv = mesh.curve(h);
      const Vec2 x = cv.point_at(0.5), t = (cv.point_at(0.5 + 1e-3) - cv.point_at(0.5 - 1e-3)).normalized();
      const Vec2 off = 1e-6 * Vec2(-t.y(), t.x());
      const Vec3 qa = mesh.frame().to_3d(x + off), qb = mesh.frame().to_3d(x - off);
      const FaceBackprojection la = lists_of(ex.compute(rec.emitter, qa)), lb = lists_of(ex.compute(rec.emitter, qb));
      EXPECT_NE(la.text(), lb.text()) << "the lists must change across an event curve";
      if (la == lb) return;
      for (int dir = 0; dir < 2; ++dir) {
        FaceBackprojection out;
        std::string rule;
        const auto r = dir == 0 ? up.cross(la, gens, qa, qb, out, &rule) : up.cross(lb, gens, qb, qa, out, &rule);
        const FaceBackprojection& want = dir == 0 ? lb : la;
        ++*crossings;
        EXPECT_EQ(int(r), int(IncrementalUpdater::Result::Ok))
            << "from " << (dir ? lb : la).text() << " to " << want.text();
        if (r == IncrementalUpdater::Result::Ok) {
          EXPECT_EQ(out.text(), want.text()) << "rule " << rule;
          *agree += out.text() == want.text();
        }
      }
    });
  }
}

TEST(EeeSurfaces, TwoSkewBarsNeedEeEEAndAreCompleteWithThem) {
  const auto without = mesh_with(two_skew_bars_scene(), false, false);
  const auto with = mesh_with(two_skew_bars_scene(), true, false);
  const EeeCounts& c = with->mesh_stats.eee;
  EXPECT_GT(c.eeee_vertices, 0);
  EXPECT_GT(c.eeee_surfaces, 0);
  EXPECT_GT(c.eeee_segments, 0);
  EXPECT_EQ(c.dropped, 0);
  const VerifyReport r0 = testing::verify_explicit(*without), r1 = testing::verify_explicit(*with);
  EXPECT_LT(r0.faces_complete, r0.faces_checked) << "the scene needs E_eEE events";
  EXPECT_EQ(r1.faces_complete, r1.faces_checked);
  EXPECT_LE(r1.worst_relative_error, 1e-6);
  // Non-emitter EEE finds nothing more here (no triple of pairwise skew edges).
  const auto all = mesh_with(two_skew_bars_scene(), true, true);
  EXPECT_EQ(all->mesh_stats.eee.surfaces, 0);
  EXPECT_GT(check_edges_on_surfaces(*with, SurfaceType::EeEE), 2);
  for (const ReceiverRecord& rec : with->dm.receivers()) EXPECT_EQ(rec.mesh->validate(), "");
  std::printf("two skew bars: %ld E_eEE surfaces, %ld pieces; complete %ld/%ld without, %ld/%ld with\n",
              c.eeee_surfaces, c.eeee_segments, r0.faces_complete, r0.faces_checked, r1.faces_complete,
              r1.faces_checked);
}

TEST(EeeSurfaces, IncrementalUpdateAcrossEeEECurvesAgreesWithExplicit) {
  const auto m = mesh_with(two_skew_bars_scene(), true, false);
  int crossings = 0, agree = 0;
  check_incremental_across(*m, SurfaceType::EeEE, &crossings, &agree);
  EXPECT_GT(crossings, 2);
  std::printf("E_eEE crossings: %d, agreeing with explicit: %d\n", crossings, agree);
}

TEST(EeeSurfaces, ThreeSkewBarsNeedNonEmitterEeeAndAreCompleteWithThem) {
  const auto without = mesh_with(three_skew_bars_scene(), true, false);
  const auto with = mesh_with(three_skew_bars_scene(), true, true);
  const EeeCounts& c = with->mesh_stats.eee;
  EXPECT_GT(c.queue, 0);
  EXPECT_GT(c.examined, 0);
  EXPECT_GE(c.quadrics, c.culled + c.surfaces);
  EXPECT_GT(c.surfaces, 0);
  EXPECT_GT(c.eee_segments, 0);
  EXPECT_EQ(c.dropped, 0);
  const VerifyReport r0 = testing::verify_explicit(*without), r1 = testing::verify_explicit(*with);
  EXPECT_LT(r0.faces_complete, r0.faces_checked) << "the scene needs non-emitter EEE events";
  EXPECT_EQ(r1.faces_complete, r1.faces_checked);
  EXPECT_LE(r1.worst_relative_error, 1e-6);
  EXPECT_GT(check_edges_on_surfaces(*with, SurfaceType::EEE), 0);
  for (const ReceiverRecord& rec : with->dm.receivers()) EXPECT_EQ(rec.mesh->validate(), "");
  std::printf(
      "three skew bars: %ld queued, %ld examined, %ld quadrics (%ld culled), %ld EEE surfaces, %ld pieces; complete "
      "%ld/%ld without, %ld/%ld with\n",
      c.queue, c.examined, c.quadrics, c.culled, c.surfaces, c.eee_segments, r0.faces_complete, r0.faces_checked,
      r1.faces_complete, r1.faces_checked);
}

TEST(EeeSurfaces, IncrementalUpdateAcrossEeeCurvesAgreesWithExplicit) {
  const auto m = mesh_with(three_skew_bars_scene(), true, true);
  int crossings = 0, agree = 0;
  check_incremental_across(*m, SurfaceType::EEE, &crossings, &agree);
  EXPECT_GT(crossings, 0);
  std::printf("EEE crossings: %d, agreeing with explicit: %d\n", crossings, agree);
}

// The grid only prunes: the same surfaces and pieces with and without it.
TEST(EeeSurfaces, GridGivesTheSameSurfaces) {
  const Scene scene = three_skew_bars_scene();
  const SceneAdjacency adj(scene);
  const VoxelGrid grid(scene);
  const auto a = nonemitter_eee_surfaces(scene, adj, &grid, 0, 0, nullptr);
  const auto b = nonemitter_eee_surfaces(scene, adj, nullptr, 0, 0, nullptr);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].generator, b[i].generator);
  const EeeCaster cg(scene, adj, &grid), cn(scene, adj, nullptr);
  for (const EeeSurface& S : a) {
    EeeScratch s1, s2;
    EeeCastCounters k1, k2;
    std::vector<EeeEvent> ev1, ev2;
    cg.cast(S, s1, k1, ev1);
    cn.cast(S, s2, k2, ev2);
    ASSERT_EQ(ev1.size(), ev2.size());
    for (size_t i = 0; i < ev1.size(); ++i) {
      EXPECT_EQ(ev1[i].receiver, ev2[i].receiver);
      EXPECT_LE((ev1[i].a - ev2[i].a).norm(), 1e-12);
      EXPECT_LE((ev1[i].b - ev2[i].b).norm(), 1e-12);
    }
  }
}

// The models of ../shared/scenes/peer-models with several blockers whose meshes need E_eEE
// events (eee-test, four-boxes) or the degenerate E_eEE planes of coplanar crossing edges
// (coplanar: overlapping triangles in one plane): every face complete against the explicit
// backprojection.
TEST(EeeSurfaces, PeerModelsWithSeveralBlockersAreComplete) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(testing::shared_dir()) / "scenes" / "peer-models";
  if (!fs::exists(dir)) GTEST_SKIP() << dir << " absent";
  for (const char* name : {"eee-test", "four-boxes", "coplanar"}) {
    const fs::path f = dir / (std::string(name) + ".obj");
    if (!fs::exists(f)) GTEST_SKIP() << f << " absent";
    MeshingOptions o;
    o.nonemitter_ev = o.eeee = o.eee = true;
    const auto m = testing::mesh_it(load_scene(f.string()), o);
    const VerifyReport r = testing::verify_explicit(*m);
    EXPECT_EQ(r.faces_complete, r.faces_checked) << name;
    EXPECT_LE(r.worst_relative_error, 1e-6) << name;
    EXPECT_EQ(m->mesh_stats.eee.dropped, 0) << name;
    if (std::string(name) == "coplanar")
      EXPECT_GT(m->mesh_stats.eee.eeee_crossing_wedges, 0);
    else
      EXPECT_GT(m->mesh_stats.eee.eeee_surfaces, 0) << name;
  }
}

}  // namespace
}  // namespace penumbra
