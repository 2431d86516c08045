// The one-blocker umbra certificate (backprojection/umbra_certificate.h) against the oracle, the
// explicit backprojection: wherever it certifies a point, the explicit lists there are empty.
#include "backprojection/umbra_certificate.h"

#include <gtest/gtest.h>

#include "face_bp_support.h"

namespace penumbra {
namespace {

// Light [0, 1]^2 at z = 2 facing down over a floor; a square plate of half-width h centred
// under it at height z (rotated so no edge is parallel to a light edge).
TEST(UmbraCertificate, OnePlateHidesTheLightOrNot) {
  const Scene big = testing::rotated_plate_scene(1.5, 1.0, 0.3);
  const RayTracer tb(big);
  const double tol = 1e-9 * big.bounds().extent();
  const ExplicitBackprojector eb(big, tb);
  // Under the plate's middle the whole light is hidden; far out on the floor it is not.
  EXPECT_TRUE(umbra_by_one_blocker(big, tb, 0, {0.5, 0.5, 0}, tol));
  EXPECT_TRUE(eb.compute(0, {0.5, 0.5, 0}).polygons.empty());
  EXPECT_FALSE(umbra_by_one_blocker(big, tb, 0, {5, 5, 0}, tol));
  // A small plate hides only part of the light from anywhere: never certified.
  const Scene small = testing::rotated_plate_scene(0.2, 1.0, 0.3);
  const RayTracer ts(small);
  for (double x : {0.3, 0.5, 0.7})
    for (double y : {0.3, 0.5, 0.7}) EXPECT_FALSE(umbra_by_one_blocker(small, ts, 0, {x, y, 0}, tol));
  // On the plate itself (its own plane): no certificate from it.
  EXPECT_FALSE(umbra_by_one_blocker(big, tb, 0, {0.5, 0.5, 1.0}, tol));
}

// Every face interior point of the builtins: certified => the explicit lists are empty; and
// the certificate does fire where furniture hides the light.
TEST(UmbraCertificate, CertifiedFacesAreEmptyInTheExplicitBackprojection) {
  for (const char* name : {"simple", "table", "desk", "cornell"}) {
    const auto m = testing::mesh_it(make_builtin_scene(name));
    const ExplicitBackprojector ex(m->scene, *m->tracer);
    const double tol = 1e-9 * m->scene.bounds().extent();
    long certified = 0, umbra = 0;
    for (const ReceiverRecord& r : m->dm.receivers())
      for (int f = 1; f < r.mesh->num_faces(); ++f) {
        const Vec3 q = r.mesh->frame().to_3d(r.mesh->interior_point(FaceHandle(f)));
        const bool empty = lists_of(ex.compute(r.emitter, q)).empty();
        umbra += empty;
        if (!umbra_by_one_blocker(m->scene, *m->tracer, r.emitter, q, tol)) continue;
        ++certified;
        EXPECT_TRUE(empty) << name << " receiver " << r.polygon << " face " << f;
      }
    if (std::string(name) == "table" || std::string(name) == "desk") EXPECT_GT(certified, 0) << name;
    std::printf("%s: %ld of %ld umbra face points certified by one blocker\n", name, certified, umbra);
  }
}

}  // namespace
}  // namespace penumbra
