// The explicit backprojection keeps a real thin strip of light: two slabs with a gap of 12 times
// the scene tolerance between them (1e-9 of the scene's size), the gap's one side made of two
// collinear edges (two boxes side by side, or a T-vertex in one polygon). Collinear edges are on
// one projected line from every point, and the pieces that rounding leaves between two such
// lines are dropped (explicit.cpp, drop_degenerate_pieces); the strip seen through the gap is
// bounded by the other slab's edge and must stay. Oracle: Eq. 1 over the strip, which is known in
// closed form (the gap's top and bottom edges bound it).
#include <gtest/gtest.h>

#include "accel/ray_tracer.h"
#include "backprojection/explicit.h"
#include "geometry/irradiance.h"
#include "scene/builder.h"

namespace penumbra {
namespace {

constexpr double kZ0 = 1.0, kZ1 = 1.01, kGap = 2e-7;

enum class LeftSide { OneBox, TwoBoxes, TVertex };

// Floor z = 0, light [0,1]^2 at z = 2 facing down (radiance 1), slabs z in [kZ0, kZ1]: the left
// one x <= 0.5, the right one x >= 0.5 + kGap.
Scene gap_scene(LeftSide left) {
  SceneBuilder b("test:thin-gap");
  b.add_emitter("light", {{0, 0, 2}, {0, 1, 2}, {1, 1, 2}, {1, 0, 2}}, RGB::Constant(1), "light");
  const ObjectId floor = b.add_object("floor", RGB::Constant(0.5), false);
  b.add_polygon(floor, {{-5, -5, 0}, {6, -5, 0}, {6, 6, 0}, {-5, 6, 0}}, "floor");
  const ObjectId l = b.add_object("left", RGB::Constant(0.5), false);
  if (left == LeftSide::OneBox) b.add_box(l, {-5, -5, kZ0}, {0.5, 6, kZ1}, "left");
  if (left == LeftSide::TwoBoxes) {
    b.add_box(l, {-5, -5, kZ0}, {0.5, 0.5, kZ1}, "left front");
    b.add_box(b.add_object("left back", RGB::Constant(0.5), false), {-5, 0.5, kZ0}, {0.5, 6, kZ1}, "left back");
  }
  if (left == LeftSide::TVertex) {
    // The box with its top face's gap-side edge split at y = 0.5 (the side face keeps one edge).
    const double x0 = -5, x1 = 0.5, y0 = -5, y1 = 6;
    b.add_polygon(l, {{x0, y0, kZ1}, {x1, y0, kZ1}, {x1, 0.5, kZ1}, {x1, y1, kZ1}, {x0, y1, kZ1}}, "top");
    b.add_polygon(l, {{x0, y0, kZ0}, {x0, y1, kZ0}, {x1, y1, kZ0}, {x1, y0, kZ0}}, "bottom");
    b.add_polygon(l, {{x1, y0, kZ0}, {x1, y1, kZ0}, {x1, y1, kZ1}, {x1, 0.5, kZ1}, {x1, y0, kZ1}}, "gap side");
    b.add_polygon(l, {{x0, y0, kZ0}, {x0, y0, kZ1}, {x0, y1, kZ1}, {x0, y1, kZ0}}, "far side");
    b.add_polygon(l, {{x0, y0, kZ0}, {x1, y0, kZ0}, {x1, y0, kZ1}, {x0, y0, kZ1}}, "front");
    b.add_polygon(l, {{x0, y1, kZ0}, {x0, y1, kZ1}, {x1, y1, kZ1}, {x1, y1, kZ0}}, "back");
  }
  b.add_box(b.add_object("right", RGB::Constant(0.5), false), {0.5 + kGap, -5, kZ0}, {6, 6, kZ1}, "right");
  return b.build();
}

TEST(ExplicitThinGap, StripBetweenCollinearEdgesAndAParallelEdgeStays) {
  for (LeftSide left : {LeftSide::OneBox, LeftSide::TwoBoxes, LeftSide::TVertex}) {
    SCOPED_TRACE(int(left));
    const Scene s = gap_scene(left);
    const RayTracer tracer(s);
    const ExplicitBackprojector ex(s, tracer);
    for (double y : {0.3, 0.5, 0.7}) {
      // From P under the gap's middle, the light is seen through the gap where the ray clears
      // both its bottom (z = kZ0) and top (z = kZ1): |x - P.x| <= kGap / kZ1 on the light (z = 2).
      const Vec3 P(0.5 + kGap / 2, y, 0), n(0, 0, 1);
      const double h = kGap / kZ1;
      const std::vector<Vec3> strip = {{P.x() - h, 0, 2}, {P.x() + h, 0, 2}, {P.x() + h, 1, 2}, {P.x() - h, 1, 2}};
      const double want = std::abs(polygon_irradiance_factor(strip, P, n));
      const double got = ex.irradiance(P, n).mean();
      ASSERT_GT(want, 0);
      EXPECT_NEAR(got, want, 1e-6 * want) << "y = " << y;
    }
  }
}

}  // namespace
}  // namespace penumbra
