// The complete mesh (paper §3, §5.1): at random points of the receivers — not the faces'
// interior points the verifier starts from — the irradiance the mesh method computes (locate
// the face, evaluate its stored backprojection, Eq. 1) equals the explicit backprojection's
// (the oracle, §2 and §4) to 1e-6 relative, on the builtin scenes up to 2desks-2chairs, the
// Cornell box and the peer models of ../shared/scenes/peer-models (skipped where absent). The
// faces' lists are computed explicitly, one per face: this checks the mesh's events (a face
// missing one has a point where its lists are wrong), not the incremental update rules of §4.1.
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>

#include "accel/ray_tracer.h"
#include "backprojection/classify.h"
#include "backprojection/explicit.h"
#include "backprojection/verifier.h"
#include "events/discontinuity_mesh.h"
#include "geometry/irradiance.h"
#include "geometry/polygon.h"
#include "io/scene_loader.h"
#include "render/estimator.h"
#include "render/mesh_estimator.h"
#include "scene/builtin.h"
#include "test_paths.h"
#include "util/random.h"

namespace penumbra {
namespace {

namespace fs = std::filesystem;

struct Comparison {
  int points = 0, bad = 0;
  double worst = 0;
  std::string first_bad;
};

// n uniform random points over the receiving polygons (by area), mesh against explicit.
Comparison compare_at_random_points(const Scene& scene, int n, uint64_t seed) {
  const RayTracer tracer(scene);
  MeshingOptions mo;  // the CLI's --events all
  mo.threads = 2;
  mo.nonemitter_ev = mo.eeee = mo.eee = true;
  DiscontinuityMesh dm = build_discontinuity_mesh(scene, mo, nullptr);
  const MeshBackprojections bps = compute_backprojections(dm, tracer, BpMethod::Explicit, 2, nullptr);
  const auto mesh = make_mesh_estimator(scene, dm, bps);
  const auto exp = make_estimator("explicit", scene, tracer, 1);
  // Receiving polygons, their triangles and receiving normals.
  struct Tri {
    PolygonId polygon;
    Vec3 a, b, c, n;
    double area;
  };
  std::vector<Tri> tris;
  double total = 0;
  for (PolygonId p = 0; p < PolygonId(scene.polygons.size()); ++p) {
    const ReceiverRecord* rec = nullptr;
    for (EmitterId k = 0; k < EmitterId(scene.emitters.size()) && !rec; ++k) rec = dm.find(p, k);
    if (!rec) continue;
    std::vector<Vec3> poly;
    for (VertexId v : scene.polygons[p].vertices) poly.push_back(scene.vertices[v]);
    for (const auto& t : triangulate_polygon(poly, scene.polygons[p].normal)) {
      const double area = 0.5 * (poly[t[1]] - poly[t[0]]).cross(poly[t[2]] - poly[t[0]]).norm();
      if (!(area > 0)) continue;
      tris.push_back({p, poly[t[0]], poly[t[1]], poly[t[2]], rec->normal, area});
      total += area;
    }
  }
  Comparison c;
  if (tris.empty()) return c;
  Pcg32 rng(seed, 17);
  EstimatorCounters counters;
  const ExplicitBackprojector oracle(scene, tracer);
  for (int i = 0; i < n; ++i) {
    double pick = rng.uniform() * total;
    size_t j = 0;
    while (j + 1 < tris.size() && pick > tris[j].area) pick -= tris[j].area, ++j;
    const Tri& t = tris[j];
    double r1 = rng.uniform(), r2 = rng.uniform();
    if (r1 + r2 > 1) r1 = 1 - r1, r2 = 1 - r2;
    const ShadingPoint x{t.a + r1 * (t.b - t.a) + r2 * (t.c - t.a), t.n, t.polygon};
    const RGB em = mesh->estimate(x, rng, counters).value;
    const RGB ee = exp->estimate(x, rng, counters).value;
    // The floor of the relative error, as the verifier's: Eq. 1's rounding scale at x, of the
    // explicit instance or (standing in for the face's lists, whose region lies in the light) of
    // the whole light, whichever is larger, summed over the lights.
    double floor = 0;
    for (EmitterId k = 0; k < EmitterId(scene.emitters.size()); ++k) {
      const Emitter& e = scene.emitters[k];
      double want_scale = 0, light_scale = 0;
      (void)irradiance(oracle.compute(k, x.p), e, x.p, x.n, &want_scale);
      PolygonWithHoles light{e.outer(), {}};
      for (int l = 1; l < e.loops(); ++l) light.holes.push_back(e.loop(l));
      (void)polygon_irradiance_factor(light, x.p, x.n, &light_scale);
      floor += kEq1RoundingFloor * e.radiance.maxCoeff() * std::max(want_scale, light_scale);
    }
    const double err = irradiance_error(em, ee, floor);
    ++c.points;
    c.worst = std::max(c.worst, err);
    if (err > 1e-6 && c.bad++ == 0) {
      std::ostringstream s;
      s << "polygon " << t.polygon << " at (" << x.p.x() << ", " << x.p.y() << ", " << x.p.z() << "): mesh "
        << em.mean() << ", explicit " << ee.mean();
      c.first_bad = s.str();
    }
  }
  return c;
}

void expect_equal(const Scene& scene, const std::string& name) {
  const Comparison c = compare_at_random_points(scene, 500, 1);
  EXPECT_EQ(c.points, 500) << name;
  EXPECT_EQ(c.bad, 0) << name << ": " << c.bad << " of " << c.points << " points differ, worst relative error "
                      << c.worst << "; first: " << c.first_bad;
}

class MeshIrradianceBuiltin : public ::testing::TestWithParam<std::string> {};

TEST_P(MeshIrradianceBuiltin, EqualsExplicitAtRandomReceiverPoints) {
  expect_equal(make_builtin_scene(GetParam()), GetParam());
}

INSTANTIATE_TEST_SUITE_P(Builtins, MeshIrradianceBuiltin,
                         ::testing::Values("simple", "table", "desk", "2desks", "cornell", "desk-chair",
                                           "2desks-2chairs"),
                         testing::SceneParamName());

TEST(MeshIrradiance, PeerModelsEqualExplicitAtRandomReceiverPoints) {
  const std::vector<std::string> files = testing::peer_model_files();
  if (files.empty()) GTEST_SKIP() << testing::shared_dir() << "/scenes/peer-models absent";
  for (const std::string& f : files) expect_equal(load_scene(f), fs::path(f).filename().string());
}

}  // namespace
}  // namespace penumbra
