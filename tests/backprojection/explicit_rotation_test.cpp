// The explicit backprojection (the oracle, paper §2 and §4) under a rigid rotation of the scene:
// it must name what a point sees the same way whatever the scene's orientation (explicit.h
// step 2). On builtin:desk turned about the vertical, the edges lying in a drawer front's plane
// (its neighbours', the handles' backs, the desk top's front) project through a point of that
// front onto one line only up to rounding; before they were put on one plane through P, the
// Booleans named that line, and opened or closed a handle's shadow onto it, point by point by
// the rounding (verify --backprojection explicit on the desk turned 0.37 rad: 209 points named
// unlike their face's interior point; 2desks turned 0.5 rad: 275, one face incomplete).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>

#include "accel/ray_tracer.h"
#include "backprojection/explicit.h"
#include "face_bp_support.h"
#include "robustness/robustness_support.h"
#include "scene/builtin.h"
#include "util/random.h"

namespace penumbra {
namespace {

// Random points of the desk's vertical polygons (the drawer fronts and their neighbours, where
// many edges lie in the receiver's plane): the explicit instance at the turned point has the
// signature of the instance at the point on the axis-aligned desk (ids are kept by
// transformed_scene). A point within rounding of an event could differ; these do not.
TEST(ExplicitRotation, TurnedDeskNamesAsTheAxisAlignedDesk) {
  const Scene s = make_builtin_scene("desk");
  const Bounds3 bb = s.bounds();
  const double cx = 0.5 * (bb.lo.x() + bb.hi.x()), cy = 0.5 * (bb.lo.y() + bb.hi.y());
  const double angle = 0.37;
  const Eigen::Affine3d xf = Eigen::Translation3d(cx, cy, 0) * Eigen::AngleAxisd(angle, Vec3::UnitZ()) *
                             Eigen::Translation3d(-cx, -cy, 0);
  const Scene r = testing::transformed_scene(s, xf);
  ASSERT_EQ(r.edges.size(), s.edges.size());
  const RayTracer ts(s), tr(r);
  const ExplicitBackprojector es(s, ts), er(r, tr);
  Pcg32 rng(7, 11);
  int points = 0, differ = 0, shadowed = 0;
  for (PolygonId p = 0; p < PolygonId(s.polygons.size()); ++p) {
    const Polygon& poly = s.polygons[p];
    if (std::abs(poly.normal.z()) > 0.5 || poly.vertices.size() != 4) continue;
    const Vec3 &a = s.vertices[poly.vertices[0]], &b = s.vertices[poly.vertices[1]],
               &d = s.vertices[poly.vertices[3]];
    for (int k = 0; k < 3; ++k) {
      // A point of the (rectangular) polygon, kept off its boundary, nudged off its plane by
      // nothing: both scenes see it on the receiver.
      const double u = 0.05 + 0.9 * rng.uniform(), v = 0.05 + 0.9 * rng.uniform();
      const Vec3 P = a + u * (b - a) + v * (d - a);
      if (s.emitters[0].normal.dot(P) - s.emitters[0].offset <= 0) continue;
      const BackprojectionInstance is = es.compute(0, P), ir = er.compute(0, xf * P);
      ++points;
      shadowed += !is.full(s.emitters[0]);
      if (is.signature() == ir.signature()) continue;
      if (++differ <= 5)
        ADD_FAILURE() << "polygon " << p << " at " << P.transpose() << "\n  axis-aligned: " << is.signature()
                      << "\n  turned:       " << ir.signature();
    }
  }
  std::printf("[ report   ] %d points on vertical polygons, %d shadowed, %d named otherwise when turned\n", points,
              shadowed, differ);
  EXPECT_GT(points, 100);
  EXPECT_GT(shadowed, points / 4);
  EXPECT_EQ(differ, 0);
}

}  // namespace
}  // namespace penumbra
