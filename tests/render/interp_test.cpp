// Interpolants of paper §5.2: the polynomial pieces reproduce polynomials of their degree, the
// tensor-product domains approximate the exact irradiance (explicit backprojection, the oracle)
// within their tolerance, node values are the faces' backprojections (Eq. 1), and
// `render --method interp` is within 1 % relative RMSE of `--method explicit` on builtin:table.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "accel/ray_tracer.h"
#include "interp/interpolants.h"
#include "render/interp_estimator.h"
#include "render/renderer.h"
#include "scene/builtin.h"
#include "util/random.h"

namespace penumbra {
namespace {

// A random polynomial sum a_ij x^i y^j with i, j <= nx, ny and i + j <= total.
struct Poly {
  std::vector<std::array<double, 3>> terms;  // a, i, j
  double operator()(const Vec2& p) const {
    double s = 0;
    for (const auto& t : terms) s += t[0] * std::pow(p.x(), t[1]) * std::pow(p.y(), t[2]);
    return s;
  }
};
Poly random_poly(int nx, int ny, int total, std::mt19937& g) {
  std::uniform_real_distribution<double> u(-1, 1);
  Poly p;
  for (int i = 0; i <= nx; ++i)
    for (int j = 0; j <= ny; ++j)
      if (i + j <= total) p.terms.push_back({u(g), double(i), double(j)});
  return p;
}

TEST(Interpolant, TensorReproducesPolynomialsOfItsDegree) {
  std::mt19937 g(7);
  std::uniform_real_distribution<double> u(0, 1);
  const Rect2 r{{0.3, -0.7}, {1.9, 0.4}};
  for (int n = 1; n <= 8; ++n) {
    const Poly p = random_poly(n, n, 2 * n, g);
    const TensorInterpolant t(r, n, [&](const Vec2& q) { return p(q); });
    EXPECT_EQ(t.degree(), n);
    for (int k = 0; k < 200; ++k) {
      const Vec2 q = r.lo + Vec2(u(g) * r.size().x(), u(g) * r.size().y());
      EXPECT_NEAR(t(q), p(q), 1e-11) << "degree " << n;
    }
    // One degree more in x is not reproduced: the test can fail.
    const Poly hi = random_poly(n + 1, 0, n + 1, g);
    const TensorInterpolant th(r, n, [&](const Vec2& q) { return hi(q); });
    double worst = 0;
    for (int k = 0; k < 200; ++k) {
      const Vec2 q = r.lo + Vec2(u(g) * r.size().x(), u(g) * r.size().y());
      worst = std::max(worst, std::abs(th(q) - hi(q)));
    }
    EXPECT_GT(worst, 1e-6) << "degree " << n;
  }
}

TEST(Interpolant, TensorNodesAreChebyshevLobattoWithExactEnds) {
  const auto x = TensorInterpolant::nodes(2.0, 5.0, 4);
  ASSERT_EQ(x.size(), 5u);
  EXPECT_EQ(x.front(), 2.0);
  EXPECT_EQ(x.back(), 5.0);
  EXPECT_NEAR(x[2], 3.5, 1e-15);
  EXPECT_NEAR(x[1], 3.5 - 1.5 * std::cos(M_PI / 4), 1e-15);
}

TEST(Interpolant, QuadraticTriangleReproducesQuadratics) {
  std::mt19937 g(11);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const Vec2 a(u(g), u(g)), b(a + Vec2(0.2 + u(g), 0.1 * u(g))), c(a + Vec2(0.1 * u(g), 0.3 + u(g)));
    const Poly p = random_poly(2, 2, 2, g);
    const QuadraticTriangle t(a, b, c, [&](const Vec2& q) { return p(q); });
    for (int k = 0; k < 6; ++k) EXPECT_DOUBLE_EQ(t.value(k), p(t.node(k)));
    const Poly cubic = random_poly(3, 3, 3, g);
    const QuadraticTriangle tc(a, b, c, [&](const Vec2& q) { return cubic(q); });
    double worst = 0;
    for (int k = 0; k < 100; ++k) {
      double l1 = u(g), l2 = u(g);
      if (l1 + l2 > 1) l1 = 1 - l1, l2 = 1 - l2;
      const Vec2 q = a + l1 * (b - a) + l2 * (c - a);
      EXPECT_NEAR(t(q), p(q), 1e-12);
      const auto l = t.barycentric(q);
      EXPECT_NEAR(l[1], l1, 1e-12);
      EXPECT_NEAR(l[2], l2, 1e-12);
      worst = std::max(worst, std::abs(tc(q) - cubic(q)));
    }
    EXPECT_GT(worst, 1e-6);  // cubics are not reproduced
  }
}

// On builtin:table: every tensor-product domain against the explicit backprojection at random
// points (tolerance x the receiver's peak), every triangle's nodes against its face's lists, and
// the domain kinds that §5.2 describes are all present.
TEST(Interpolant, TableDomainsAgainstExactIrradiance) {
  const Scene scene = make_builtin_scene("table");
  const RayTracer tracer(scene);
  InterpForRendering ir;
  InterpolantOptions o;
  o.threads = 2;
  ir.build(scene, tracer, BpMethod::Incremental, o);
  const auto exact = make_estimator("explicit", scene, tracer, 1);
  EXPECT_GT(ir.stats.tensor_domains, 10);
  EXPECT_GT(ir.stats.quadratic_triangles, 100);
  EXPECT_GT(ir.stats.penumbral_groups, 0);
  EXPECT_EQ(ir.stats.tensor_over_tolerance, 0);
  std::mt19937 g(3);
  std::uniform_real_distribution<double> u(0, 1);
  const BackprojectionEvaluator eval(scene);
  BpScratch scratch;
  long checked = 0;
  const auto& recs = ir.mesh.dm.receivers();
  for (size_t ri = 0; ri < recs.size(); ++ri) {
    const ReceiverRecord& rec = recs[ri];
    const ReceiverInterpolant& in = ir.interpolants.receivers()[ri];
    const Emitter& em = scene.emitters[rec.emitter];
    for (const TensorInterpolant& t : in.tensor()) {
      for (int k = 0; k < 8; ++k) {
        const Rect2& r = t.domain();
        const Vec2 q = r.lo + Vec2(u(g) * r.size().x(), u(g) * r.size().y());
        const Vec3 P = rec.mesh->frame().to_3d(q);
        Pcg32 rng(1, 0);
        EstimatorCounters c;
        const double f_exact = exact->estimate({P, rec.normal, rec.polygon}, rng, c).value[0] / em.radiance[0];
        EXPECT_NEAR(in.factor(q), f_exact, o.tolerance * in.peak())
            << "polygon " << rec.polygon << " P " << P.transpose() << " rect " << r.lo.transpose() << " / "
            << r.hi.transpose() << " deg " << t.degree() << " n " << rec.normal.transpose() << " peak " << in.peak();
        ++checked;
      }
    }
    for (const auto& tri : in.triangles()) {
      const FaceBackprojection* bp = ir.mesh.bps.of(*rec.mesh, FaceHandle(tri.face));
      ASSERT_NE(bp, nullptr);
      for (int k = 0; k < 6; k += 5) {  // a corner and a midpoint
        const Vec3 P = rec.mesh->frame().to_3d(tri.q.node(k));
        const double full = eval.factor(full_lists(rec.emitter, em), P, rec.normal, scratch);
        const double f =
            em.normal.dot(P) <= em.offset ? 0.0 : std::clamp(eval.factor(*bp, P, rec.normal, scratch), 0.0, full);
        EXPECT_NEAR(tri.q.value(k), f, 1e-15 + 1e-12 * std::abs(f));
      }
    }
  }
  EXPECT_GT(checked, 80);
}

struct ImageError {
  double rmse = 0, mean_ref = 0;
  double relative() const { return mean_ref > 0 ? rmse / mean_ref : 0; }
};
ImageError image_error(const Image& a, const Image& b) {
  ImageError e;
  for (size_t i = 0; i < a.pixels().size(); ++i) e.mean_ref += b.pixels()[i].mean();
  e.mean_ref /= double(b.pixels().size());
  e.rmse = rmse(a, b);
  return e;
}

TEST(InterpRender, WithinOnePercentOfExplicitOnTable) {
  const Scene scene = make_builtin_scene("table");
  const RayTracer tracer(scene);
  InterpForRendering ir;
  InterpolantOptions io;
  io.threads = 2;
  const auto est = ir.build(scene, tracer, BpMethod::Incremental, io);
  const auto exp = make_estimator("explicit", scene, tracer, 1);
  RenderOptions o;
  o.width = 160, o.height = 120, o.threads = 2;
  const Image a = render(scene, tracer, est.get(), o, nullptr);
  const Image b = render(scene, tracer, exp.get(), o, nullptr);
  const ImageError e = image_error(a, b);
  std::printf("table interp vs explicit: relative RMSE %.5f\n", e.relative());
  EXPECT_LE(e.relative(), 0.01);
  EXPECT_GT(e.mean_ref, 0);
}

// Every builtin scene: interp against mesh and explicit, printed; the interpolants must follow
// the mesh they interpolate wherever its lists are physical, so the bound is loose only by
// what the clamp to [0, F(whole emitter)] removes from incomplete meshes.
class InterpRenderAll : public ::testing::TestWithParam<const char*> {};
TEST_P(InterpRenderAll, ReportsErrorAgainstMeshAndExplicit) {
  const Scene scene = make_builtin_scene(GetParam());
  const RayTracer tracer(scene);
  InterpForRendering ir;
  InterpolantOptions io;
  io.threads = 2;
  const auto est = ir.build(scene, tracer, BpMethod::Incremental, io);
  const auto mesh = make_mesh_estimator(scene, ir.mesh.dm, ir.mesh.bps);
  const auto exp = make_estimator("explicit", scene, tracer, 1);
  RenderOptions o;
  o.width = 96, o.height = 72, o.threads = 2;
  const Image a = render(scene, tracer, est.get(), o, nullptr);
  const Image m = render(scene, tracer, mesh.get(), o, nullptr);
  const Image x = render(scene, tracer, exp.get(), o, nullptr);
  const ImageError em = image_error(a, m), ex = image_error(a, x), mx = image_error(m, x);
  std::printf(
      "%s: interp vs mesh %.4f, interp vs explicit %.4f (mesh vs explicit %.4f), %ld tensor domains, %ld triangles\n",
      GetParam(), em.relative(), ex.relative(), mx.relative(), ir.stats.tensor_domains, ir.stats.quadratic_triangles);
  // Not worse than the mesh it interpolates by more than 1 % of the image mean.
  EXPECT_LE(ex.relative(), mx.relative() + 0.01);
}
INSTANTIATE_TEST_SUITE_P(Builtin, InterpRenderAll,
                         ::testing::Values("simple", "table", "desk", "desk-chair", "2desks", "2desks-2chairs",
                                           "cornell"),
                         [](const auto& i) {
                           std::string s = i.param;
                           for (char& c : s)
                             if (c == '-') c = '_';
                           return s;
                         });

}  // namespace
}  // namespace penumbra
