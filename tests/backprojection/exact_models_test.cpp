// Exactness on real models and on the hand-built minimal scenes of each cause found on them: the
// mesh's stored backprojections against the explicit backprojection (the oracle), by the
// verifier and at random points of the receivers (not the faces' interior points).
#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <set>

#include "backprojection/classify.h"
#include "backprojection/explicit.h"
#include "backprojection/instance.h"
#include "backprojection/verifier.h"
#include "face_bp_support.h"
#include "geometry/irradiance.h"
#include "io/obj_reader.h"
#include "io/scene_loader.h"
#include "render/mc.h"
#include "test_paths.h"

namespace penumbra {
namespace {

namespace fs = std::filesystem;
using testing::mesh_it;

struct Agreement {
  long points = 0;
  double worst = 0;  // relative irradiance error, |E_mesh - E_explicit| / max(E_explicit, 1e-9 E_unoccluded)
  std::string where;
};

// Uniform random points of every receiver polygon: locate the face, evaluate its stored lists
// (Eq. 1), compare with the explicit backprojection's irradiance at the same point.
Agreement mesh_vs_explicit(const testing::MeshedScene& m, const MeshBackprojections& bps, int per_receiver,
                           uint64_t seed) {
  const Scene& s = m.scene;
  const ExplicitBackprojector oracle(s, *m.tracer);
  const BackprojectionEvaluator eval(s);
  BpScratch scratch;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  Agreement a;
  for (const ReceiverRecord& rec : m.dm.receivers()) {
    const Polygon& p = s.polygons[rec.polygon];
    const Emitter& em = s.emitters[rec.emitter];
    std::vector<double> cum;  // fan triangles by area
    double total = 0;
    for (size_t i = 1; i + 1 < p.vertices.size(); ++i) {
      total += 0.5 * (s.vertex(p, int(i)) - s.vertex(p, 0)).cross(s.vertex(p, int(i + 1)) - s.vertex(p, 0)).norm();
      cum.push_back(total);
    }
    for (int k = 0; k < per_receiver; ++k) {
      const size_t t = size_t(std::lower_bound(cum.begin(), cum.end(), U(rng) * total) - cum.begin());
      double u = U(rng), v = U(rng);
      if (u + v > 1) u = 1 - u, v = 1 - v;
      const Vec3 a0 = s.vertex(p, 0), a1 = s.vertex(p, int(t + 1)), a2 = s.vertex(p, int(t + 2));
      const Vec3 P = a0 + u * (a1 - a0) + v * (a2 - a0);
      const LocateResult loc = rec.mesh->locate(rec.mesh->frame().to_2d(P));
      if (loc.kind != LocateResult::Kind::Face || loc.face.i <= 0) continue;
      const FaceBackprojection* bp = bps.of(*rec.mesh, loc.face);
      if (!bp) continue;
      const double e_mesh = eval.irradiance(*bp, P, rec.normal, scratch).mean();
      const double e_exact = irradiance(oracle.compute(rec.emitter, P), em, P, rec.normal).mean();
      const double e_free = irradiance_from_emitter(em, P, rec.normal).mean();
      const double err = std::abs(e_mesh - e_exact) / std::max(e_exact, 1e-9 * e_free + 1e-300);
      ++a.points;
      if (err > a.worst) {
        a.worst = err;
        a.where = "receiver " + std::to_string(rec.polygon) + " emitter " + std::to_string(rec.emitter) + " face " +
                  std::to_string(loc.face.i);
      }
    }
  }
  return a;
}

// Meshes `scene`, computes the incremental backprojections, and requires the verifier to pass and
// the mesh irradiance to equal the explicit one at >= `points` random receiver points (none: 0).
void expect_exact(Scene scene, long points, int points_per_face = 4) {
  const auto m = mesh_it(std::move(scene));
  BackprojectionStats st;
  const MeshBackprojections bps = compute_backprojections(m->dm, *m->tracer, BpMethod::Incremental, 1, &st);
  VerifyOptions o;
  o.points_per_face = points_per_face;
  o.threads = 1;
  const VerifyReport r = verify_backprojections(m->dm, bps, *m->tracer, o);
  EXPECT_TRUE(r.pass()) << m->scene.source << ": " << r.faces_complete << "/" << r.faces_checked << " complete; "
                        << (r.incomplete.empty() ? "" : r.incomplete[0].stored + " vs " + r.incomplete[0].expected);
  if (points == 0) return;
  const int receivers = std::max<int>(1, int(m->dm.receivers().size()));
  const Agreement a = mesh_vs_explicit(*m, bps, int((points + receivers - 1) / receivers) + 20, 7);
  EXPECT_GE(a.points, points) << m->scene.source;
  EXPECT_LE(a.worst, 1e-6) << m->scene.source << " at " << a.where;
}

// A light tilted so its plane cuts the floor, nothing else: beyond the trace of its plane the
// floor sees the light from behind (nothing); the trace is a mesh edge and the faces on its two
// sides are empty and lit.
TEST(ExactCauses, LightPlaneCutsTheReceiver) {
  SceneBuilder b("test:light-split");
  const ObjectId floor = b.add_object("floor", RGB::Constant(0.8), false);
  b.add_polygon(floor, {{-3, -3, 0}, {3, -3, 0}, {3, 3, 0}, {-3, 3, 0}}, "floor");
  // Normal (0.6, 0, -0.8): the plane 0.6 x - 0.8 z = -0.8 meets z = 0 at x = -4/3.
  b.add_emitter("light", {{0, 0, 1}, {0.4, 0.5, 1.3}, {0.4, -0.5, 1.3}}, RGB::Constant(10), "light");
  Scene s = b.build();
  const auto m = mesh_it(s);
  ASSERT_EQ(m->dm.receivers().size(), 1u);
  const ReceiverMesh& mesh = *m->dm.receivers()[0].mesh;
  bool trace = false;
  for (int e = 0; e < mesh.num_edges(); ++e)
    for (const Generator& g : mesh.generators(EdgeHandle(e))) trace |= g.type == SurfaceType::EmitterPlane;
  EXPECT_TRUE(trace);
  EXPECT_EQ(mesh.num_faces(), 3);  // unbounded + the two sides
  expect_exact(std::move(s), 500);
}

// A blocker hinged on an edge of the light (sharing two of its vertices), and one touching it at
// a vertex: the shared vertices project onto themselves (the explicit computation puts blocker
// vertices that lie on the emitter plane exactly on it), and the wedges through a blocker edge
// that starts on the emitter plane end on the plane's trace. The light is tilted so its plane
// cuts the floor.
TEST(ExactCauses, BlockerSharingAnEdgeOrAVertexWithTheLight) {
  const Vec3 a(-0.3, 0.3, 1.0), b(0.3, 0.3, 1.0), c(0.0, -0.2, 1.4);  // normal has -z: faces the floor
  for (int shared = 1; shared <= 2; ++shared) {
    SceneBuilder sb("test:hinged-" + std::to_string(shared));
    const ObjectId floor = sb.add_object("floor", RGB::Constant(0.8), false);
    sb.add_polygon(floor, {{-4, -4, 0}, {4, -4, 0}, {4, 4, 0}, {-4, 4, 0}}, "floor");
    sb.add_emitter("light", {a, b, c}, RGB::Constant(10), "light");
    const ObjectId o = sb.add_object("blocker", RGB::Constant(0.5), true);
    if (shared == 2)
      sb.add_polygon(o, {a, b, Vec3(0.05, 0.6, 0.55)}, "hinged");
    else
      sb.add_polygon(o, {b, Vec3(0.5, 0.2, 0.6), Vec3(0.1, 0.45, 0.5)}, "corner");
    Scene s = sb.build();
    ASSERT_LT(s.emitters[0].normal.z(), 0);
    SCOPED_TRACE(s.source);
    expect_exact(std::move(s), 500);
  }
}

// A box pushed through the floor (interpenetrating; the builder warns): the lines where its
// sides pass through the floor are contact edges, and the shadow is exact on both sides of them.
TEST(ExactCauses, BoxThroughTheFloor) {
  SceneBuilder b("test:box-through-floor");
  const ObjectId floor = b.add_object("floor", RGB::Constant(0.8), false);
  b.add_polygon(floor, {{-4, -4, 0}, {6, -4, 0}, {6, 6, 0}, {-4, 6, 0}}, "floor");
  // A light off to the side (rotated 20 degrees, no edge parallel to the box's), so the floor
  // around the box is lit or in penumbra, and no plane of a box face cuts it.
  std::vector<Vec3> light;
  for (int i = 0; i < 4; ++i) {
    const double a = 20.0 * M_PI / 180.0 - M_PI / 2 * i;  // clockwise seen from above: faces down
    light.emplace_back(2.5 + 0.5 * std::cos(a), 2.5 + 0.5 * std::sin(a), 2.5);
  }
  b.add_emitter("light", light, RGB::Constant(10), "light");
  const ObjectId o = b.add_object("box", RGB::Constant(0.5), false);
  b.add_box(o, Vec3(-0.5, -0.5, -0.3), Vec3(0.5, 0.5, 0.6), "box");
  Scene s = b.build();
  bool warned = false;
  for (const std::string& w : s.warnings) warned |= w.find("interpenetrate") != std::string::npos;
  EXPECT_TRUE(warned);
  for (PolygonId p : s.objects[o].polygons) {  // only emitter EV events: no face plane cuts the light
    int pos = 0, neg = 0;
    for (const Vec3& v : s.emitters[0].vertices) (s.polygons[p].normal.dot(v) - s.polygons[p].offset > 0 ? pos : neg)++;
    ASSERT_TRUE(pos == 0 || neg == 0) << "box face " << p;
  }
  expect_exact(std::move(s), 500);
}

// The single-blocker models of ../shared/scenes/peer-models.
TEST(ExactModels, SingleBlockerPeerModels) {
  const fs::path dir = fs::path(testing::shared_dir()) / "scenes" / "peer-models";
  if (!fs::exists(dir)) GTEST_SKIP() << dir << " absent";
  for (const char* name :
       {"adjacent", "light-split", "backface-light", "contact-shadow", "circle-light", "penetrating-cube"}) {
    const fs::path f = dir / (std::string(name) + ".obj");
    if (!fs::exists(f)) continue;
    SCOPED_TRACE(name);
    expect_exact(load_scene(f.string()), 500);
  }
}

// circle-light's disc is 6 coplanar triangles in the file; loaded, it is one octagonal light, and
// its irradiance (explicit, with the blocker) is that of the 6 triangles as separate lights
// summed, at random points of the floor and of the blocker — to 1e-6 relative: the file's six
// digits leave each triangle in its own plane, ~1e-7 apart from the octagon's.
void expect_same_as_its_faces(const Scene& merged, const fs::path& f, int faces, double rel, int min_shadowed);

TEST(ExactModels, MergedCircleLightEqualsItsTriangles) {
  const fs::path f = fs::path(testing::shared_dir()) / "scenes" / "peer-models" / "circle-light.obj";
  if (!fs::exists(f)) GTEST_SKIP() << f << " absent";
  const Scene merged = load_scene(f.string());
  ASSERT_EQ(merged.emitters.size(), 1u);
  EXPECT_EQ(merged.emitters[0].vertices.size(), 8u);
  expect_same_as_its_faces(merged, f, 6, 1e-6, 0);
}

// The OBJ file's scene with every emitter face a light of its own (wound like the merged light).
Scene emitter_faces_as_lights(const fs::path& f, const Vec3& normal, int* faces) {
  const ObjData data = read_obj(f.string());
  SceneBuilder b(f.filename().string() + " as separate faces");
  *faces = 0;
  for (const ObjGroup& g : data.groups) {
    if (g.emitter()) {
      for (const ObjFace& face : g.faces) {
        std::vector<Vec3> v = face.vertices;
        const Vec3 n = (v[1] - v[0]).cross(v[2] - v[0]);
        if (n.dot(normal) < 0) std::reverse(v.begin(), v.end());
        b.add_emitter("tri" + std::to_string((*faces)++), v, g.radiance, "");
      }
      continue;
    }
    const ObjectId o = b.add_object(g.name, g.reflectance, true);
    for (const ObjFace& face : g.faces) b.add_polygon_lenient(o, face.vertices, "");
  }
  return b.build();
}

// The merged light's explicit irradiance (with the blockers) against its faces' as separate
// lights summed, and the unoccluded Eq. 1 likewise, at random points of every polygon.
void expect_same_as_its_faces(const Scene& merged, const fs::path& f, int faces, double rel, int min_shadowed) {
  int n = 0;
  const Scene split = emitter_faces_as_lights(f, merged.emitters[0].normal, &n);
  ASSERT_EQ(n, faces);
  ASSERT_EQ(split.emitters.size(), size_t(faces));
  ASSERT_EQ(split.polygons.size(), merged.polygons.size());
  const RayTracer tm(merged), ts(split);
  const ExplicitBackprojector em(merged, tm), es(split, ts);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(0, 1);
  int compared = 0, shadowed = 0;
  for (int k = 0; k < 400; ++k) {
    const Polygon& p = merged.polygons[k % merged.polygons.size()];
    double u = U(rng), v = U(rng);
    if (u + v > 1) u = 1 - u, v = 1 - v;
    const Vec3 a = merged.vertex(p, 0), P = a + u * (merged.vertex(p, 1) - a) + v * (merged.vertex(p, 2) - a);
    const Vec3 n = p.normal.dot(merged.emitters[0].vertices[0] - P) >= 0 ? p.normal : Vec3(-p.normal);
    const double e_merged = em.irradiance(P, n).mean(), e_split = es.irradiance(P, n).mean();
    EXPECT_NEAR(e_merged, e_split, rel * std::max(1.0, e_split)) << P.transpose();
    double free_split = 0;
    for (const Emitter& e : split.emitters) free_split += irradiance_from_emitter(e, P, n).mean();
    const double free_merged = irradiance_from_emitter(merged.emitters[0], P, n).mean();
    EXPECT_NEAR(free_merged, free_split, rel * std::max(1.0, free_split)) << P.transpose();
    compared += e_split > 0;
    shadowed += e_split < free_split * (1 - 1e-6);
  }
  EXPECT_GT(compared, 200);
  EXPECT_GE(shadowed, min_shadowed) << "the blockers must shadow some of the points";
}

// A square ring light of 8 triangles around a square hole, over a floor with a plate (no edge
// parallel to the light's) partly under the hole: loaded, one light with a hole (area 4 - 0.64); its irradiance equals
// its triangles' summed (the oracle: separate lights, no merging) at random points, with and without the plate's
// shadow; every face's incremental lists equal the explicit backprojection (the verifier: the events of the hole's
// vertices and edges are all in the mesh) and are exact at random receiver points; Monte Carlo samples it (area, never
// in the hole).
TEST(ExactModels, AnnulusLightEqualsItsTrianglesAndMeshesExactly) {
  const fs::path f = fs::path(testing::source_dir()) / "tests" / "data" / "annulus-light.obj";
  Scene merged = load_scene(f.string());
  ASSERT_EQ(merged.emitters.size(), 1u);
  const Emitter& e = merged.emitters[0];
  EXPECT_EQ(e.loops(), 2);
  EXPECT_EQ(e.loop_end(0), 4);
  EXPECT_EQ(e.loop_end(1), 8);
  EXPECT_NEAR(e.area, 4 - 0.64, 1e-12);
  EXPECT_LT(e.normal.z(), 0);
  expect_same_as_its_faces(merged, f, 8, 1e-9, 20);

  const EmitterSampler sampler(e);
  EXPECT_NEAR(sampler.area(), e.area, 1e-12);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> U(0, 1);
  for (int k = 0; k < 500; ++k) {
    const Vec3 x = sampler.sample(U(rng), U(rng));
    EXPECT_FALSE(std::abs(x.x()) < 0.4 - 1e-12 && std::abs(x.y()) < 0.4 - 1e-12) << x.transpose();
    EXPECT_TRUE(std::abs(x.x()) <= 1 + 1e-12 && std::abs(x.y()) <= 1 + 1e-12) << x.transpose();
  }
  expect_exact(std::move(merged), 500);
}

}  // namespace
}  // namespace penumbra

namespace penumbra {
namespace {

// Randomized: one convex prism (random convex base, random rotation; with its quads split into
// coplanar triangles on odd seeds) over a floor, under a random light: a triangle, quad or
// pentagon tilted up to 60 degrees (on some seeds its plane cuts the floor, on many a plane of a
// prism face cuts it: faces seen edge-on), and on every fifth seed a light hinged on a top edge
// of the prism (sharing that edge), leaning out and down from it.
Scene random_prism_scene(uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  SceneBuilder b("test:random-prism-" + std::to_string(seed));
  const ObjectId floor = b.add_object("floor", RGB::Constant(0.8), false);
  b.add_polygon(floor, {{-8, -8, 0}, {8, -8, 0}, {8, 8, 0}, {-8, 8, 0}}, "floor");
  // The light: a regular k-gon of radius 0.3-0.6 at height 2.5-3, tilted, facing down.
  const int k = 3 + int(U(rng) * 3);
  const double tilt = U(rng) * 60.0 * M_PI / 180.0, az = U(rng) * 2 * M_PI, r = 0.3 + 0.3 * U(rng);
  const Vec3 n(std::sin(tilt) * std::cos(az), std::sin(tilt) * std::sin(az), -std::cos(tilt));
  const Vec3 u = n.cross(Vec3::UnitX()).normalized(), v = n.cross(u);
  const Vec3 c(U(rng) - 0.5, U(rng) - 0.5, 2.5 + 0.5 * U(rng));
  std::vector<Vec3> light;
  const double phase = U(rng);
  for (int i = 0; i < k; ++i) {
    const double a = phase + 2 * M_PI * i / k;
    light.push_back(c + r * (std::cos(a) * u + std::sin(a) * v));
  }
  if ((light[1] - light[0]).cross(light[2] - light[0]).dot(n) < 0) std::reverse(light.begin(), light.end());
  // The prism: a convex base of 3-6 vertices at sorted random angles, height 0.2-0.6, rotated.
  const int m = 3 + int(U(rng) * 4);
  std::vector<double> ang;
  for (int i = 0; i < m; ++i) ang.push_back(U(rng) * 2 * M_PI);
  std::sort(ang.begin(), ang.end());
  const double h = 0.2 + 0.4 * U(rng);
  Eigen::Matrix3d R =
      (Eigen::AngleAxisd(U(rng) * 2 * M_PI, Vec3::UnitZ()) * Eigen::AngleAxisd(U(rng) * M_PI / 3, Vec3::UnitX()))
          .toRotationMatrix();
  const Vec3 at(U(rng) - 0.5, U(rng) - 0.5, 0.8 + 0.6 * U(rng));
  std::vector<Vec3> lo, hi;
  for (double a : ang) {
    lo.push_back(at + R * Vec3(0.5 * std::cos(a), 0.5 * std::sin(a), 0));
    hi.push_back(at + R * Vec3(0.5 * std::cos(a), 0.5 * std::sin(a), h));
  }
  if (seed % 5 == 0) {
    // Hinged on the top edge (hi[i], hi[i+1]) that is highest: a quad leaning out from the
    // prism and down (its front, the side facing away from the prism and down, lights the floor).
    int e = 0;
    for (int i = 1; i < m; ++i)
      if (hi[i].z() + hi[(i + 1) % m].z() > hi[e].z() + hi[(e + 1) % m].z()) e = i;
    const Vec3 p0 = hi[e], p1 = hi[(e + 1) % m], mid = 0.5 * (p0 + p1);
    const Vec3 axis = (p1 - p0).normalized();
    Vec3 out = mid - at;
    out -= out.dot(axis) * axis;
    out -= out.dot(Vec3::UnitZ()) * Vec3::UnitZ();
    out.normalize();
    const double down = (0.2 + 0.5 * U(rng)), len = 0.3 + 0.4 * U(rng);
    const Vec3 d = (out - down * Vec3::UnitZ()).normalized() * len;
    light = {p0, p1, p1 + d, p0 + d};
    const Vec3 ln = (light[1] - light[0]).cross(light[2] - light[0]);
    if (ln.z() > 0) std::reverse(light.begin(), light.end());
  }
  b.add_emitter("light", light, RGB::Constant(10), "light");
  const ObjectId o = b.add_object("prism", RGB::Constant(0.5), false);
  const bool tri = seed % 2 == 1;
  std::vector<std::vector<Vec3>> faces;
  faces.push_back(std::vector<Vec3>(lo.rbegin(), lo.rend()));  // bottom, outward
  faces.push_back(hi);
  for (int i = 0; i < m; ++i) {
    const int j = (i + 1) % m;
    if (tri) {
      faces.push_back({lo[i], lo[j], hi[j]});
      faces.push_back({lo[i], hi[j], hi[i]});
    } else {
      faces.push_back({lo[i], lo[j], hi[j], hi[i]});
    }
  }
  for (const auto& f : faces) b.add_polygon(o, f, "");
  return b.build();
}

// Every seed's mesh holds every event (explicit lists complete), and every face whose explicit
// lists are complete has complete incremental lists: the update rules, faces seen edge-on
// included, lose nothing.
TEST(ExactRandom, ConvexPrismUnderRandomLights) {
  int cut_floor = 0, triangulated = 0, face_planes = 0, hinged = 0, complete_seeds = 0;
  long fallbacks = 0;
  std::string lacking;
  for (uint64_t seed = 1; seed <= 50; ++seed) {
    Scene s = random_prism_scene(seed);
    ASSERT_EQ(s.emitters.size(), 1u) << s.source;
    triangulated += seed % 2 == 1;
    hinged += seed % 5 == 0;
    const Emitter& em = s.emitters[0];
    bool cuts = false;
    for (VertexId v : s.polygons[0].vertices) cuts |= em.normal.dot(s.vertices[v]) - em.offset < 0;
    cut_floor += cuts;
    bool plane_cuts = false;
    for (PolygonId p = 1; p < PolygonId(s.polygons.size()); ++p) {
      int pos = 0, neg = 0;
      for (const Vec3& q : em.vertices) {
        const double d = s.polygons[p].normal.dot(q) - s.polygons[p].offset;
        pos += d > 1e-9, neg += d < -1e-9;
      }
      plane_cuts |= pos && neg;
    }
    face_planes += plane_cuts;
    SCOPED_TRACE(s.source);
    const auto m = mesh_it(std::move(s));
    BackprojectionStats st;
    const MeshBackprojections inc = compute_backprojections(m->dm, *m->tracer, BpMethod::Incremental, 1, &st);
    VerifyOptions o;
    o.points_per_face = 3;
    o.threads = 1;
    const VerifyReport ri = verify_backprojections(m->dm, inc, *m->tracer, o);
    const VerifyReport re = testing::verify_explicit(*m);
    std::set<std::tuple<int, int, int>> lacks;
    for (const IncompleteFace& f : re.incomplete) lacks.insert({f.polygon, f.emitter, f.face});
    for (const IncompleteFace& f : ri.incomplete)
      EXPECT_TRUE(lacks.count({f.polygon, f.emitter, f.face}))
          << "receiver " << f.polygon << " face " << f.face << ": incremental " << f.stored << ", explicit "
          << f.expected;
    fallbacks += st.fallbacks;
    if (re.faces_complete == re.faces_checked)
      ++complete_seeds;
    else
      lacking += " " + std::to_string(seed);
  }
  std::printf(
      "[ report   ] 50 seeds (%d triangulated, %d with the light's plane cutting the floor, %d with a prism "
      "face's plane cutting the light, %d hinged lights); %d with every event in the mesh (lacking:%s); "
      "%ld explicit fallbacks\n",
      triangulated, cut_floor, face_planes, hinged, complete_seeds, lacking.c_str(), fallbacks);
  EXPECT_EQ(complete_seeds, 50) << "seeds whose mesh lacks an event:" << lacking;
  EXPECT_GT(cut_floor, 0);
  EXPECT_GT(face_planes, 10);
  EXPECT_EQ(hinged, 10);
}

// Seeds of the randomized prism kept as regression cases, verified completely with more points
// per face: triangulated prisms whose coplanar triangles are seen edge-on (one face: the
// diagonal is no silhouette edge; seeds 1, 9, 17).
TEST(ExactRandom, ConvexPrismRegressionSeeds) {
  for (uint64_t seed : {1u, 9u, 17u}) {
    Scene s = random_prism_scene(seed);
    SCOPED_TRACE(s.source);
    expect_exact(std::move(s), 0, 6);
  }
}

}  // namespace
}  // namespace penumbra
