// The exact mesh renderer (paper §5.1): the `mesh` render of builtin:simple equals the
// `explicit` render to 1e-6 relative in every pixel that sees a meshed receiver.
#include <gtest/gtest.h>

#include <random>

#include "accel/ray_tracer.h"
#include "render/camera.h"
#include "render/mesh_estimator.h"
#include "render/renderer.h"
#include "scene/builtin.h"

namespace penumbra {
namespace {

TEST(MeshRender, EqualsExplicitRenderOnSimple) {
  const Scene scene = make_builtin_scene("simple");
  const RayTracer tracer(scene);
  MeshForRendering mesh;
  const auto est_mesh = mesh.build(scene, tracer, BpMethod::Incremental, 1);
  const auto est_exp = make_estimator("explicit", scene, tracer, 1);
  RenderOptions o;
  o.width = 256, o.height = 192, o.threads = 2, o.quantity = Quantity::Irradiance, o.spp = 1;
  const Image a = render(scene, tracer, est_mesh.get(), o, nullptr);
  const Image b = render(scene, tracer, est_exp.get(), o, nullptr);
  const PinholeCamera cam(scene.cameras.front(), o.width, o.height);
  const PixelSampler sampler(o.spp, o.seed);
  int meshed = 0, shadowed = 0;
  double peak = 0;
  for (int y = 0; y < o.height; ++y)
    for (int x = 0; x < o.width; ++x) peak = std::max(peak, b.at(x, y).maxCoeff());
  for (int y = 0; y < o.height; ++y)
    for (int x = 0; x < o.width; ++x) {
      const Vec2 off = sampler.position(x, y, 0);  // the pixel's one sample
      const Ray ray = cam.ray(x + off.x(), y + off.y());
      const Hit hit = tracer.intersect(ray.origin, ray.dir, 0.0, INFINITY);
      if (!hit.hit || !mesh.dm.find(hit.polygon, 0)) continue;
      ++meshed;
      const RGB ea = a.at(x, y), eb = b.at(x, y);
      // Relative to the pixel's value, with a floor of 1e-9 of the image's peak (black umbra).
      EXPECT_LE((ea - eb).abs().maxCoeff(), 1e-6 * std::max(eb.maxCoeff(), 1e-3 * peak)) << "pixel " << x << "," << y;
      shadowed += eb.maxCoeff() < 0.99 * peak;
    }
  EXPECT_GT(meshed, o.width * o.height / 4);
  EXPECT_GT(shadowed, 100);
}

// The face index's cell grid (render/mesh_estimator.h MeshFaceIndex) answers only where
// ReceiverMesh::locate, the mesh's exact point location, finds the same face away from every
// edge: at random points of every receiver of a complete mesh (table) and of one with many
// penumbral faces (2desks-2chairs), and at points within a few snap distances of edges (where
// it must not answer). It must answer for most points, or it saves nothing.
TEST(MeshRender, FaceIndexGridAgreesWithLocate) {
  for (const char* name : {"table", "2desks-2chairs"}) {
    const Scene scene = make_builtin_scene(name);
    const RayTracer tracer(scene);
    MeshForRendering mesh;
    mesh.compute(scene, tracer, BpMethod::None, 2);
    std::mt19937_64 rng(5);
    long points = 0, answered = 0, near_edges = 0;
    LocateScratch scratch;
    for (size_t ri = 0; ri < mesh.dm.receivers().size(); ++ri) {
      const ReceiverMesh& m = *mesh.dm.receivers()[ri].mesh;
      const MeshFaceIndex::Receiver& r = mesh.faces.receiver(ri);
      Box2 box;
      for (const Vec2& q : m.outline()) box.extend(q);
      std::uniform_real_distribution<double> ux(box.lo.x(), box.hi.x()), uy(box.lo.y(), box.hi.y()), u01(0, 1);
      const auto check = [&](const Vec2& p) {
        const int g = r.face_at(p);
        if (g <= 0) return false;
        const LocateResult lr = m.locate(p, FaceHandle(), scratch);
        EXPECT_EQ(int(lr.kind), int(LocateResult::Kind::Face)) << name << " receiver " << ri;
        EXPECT_EQ(lr.face.i, g) << name << " receiver " << ri;
        return true;
      };
      for (int i = 0; i < 200; ++i) ++points, answered += check(Vec2(ux(rng), uy(rng)));
      // Points on and beside every edge (up to 1.8 snap distances off it: the grid pads edges by 2).
      for (int e = 0; e < m.num_edges(); ++e) {
        const Curve& c = m.curve(EdgeHandle(e));
        const Vec2 q = c.point_at(u01(rng)), t = c.tangent_out(true);
        for (int k = 0; k < 4; ++k) near_edges += check(q + 0.6 * k * m.snap_tolerance() * Vec2(-t.y(), t.x()));
      }
    }
    std::printf("[ grid     ] %s: %ld of %ld random points answered by the grid; %ld near edges\n", name, answered,
                points, near_edges);
    EXPECT_GT(answered, points / 2) << name;
    EXPECT_EQ(near_edges, 0) << name;
  }
}

}  // namespace
}  // namespace penumbra
