// The exact mesh renderer (paper §5.1): the `mesh` render of builtin:simple equals the
// `explicit` render to 1e-6 relative in every pixel that sees a meshed receiver.
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace penumbra
