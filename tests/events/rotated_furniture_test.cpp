// Furniture rotated by a generic angle about the vertical, light included, is the same
// configuration as the axis-aligned one: the exact degeneracies of the axis-aligned desks (edges
// of one height crossing, edges parallel to a light edge) become near-degeneracies of rounding
// size, which the events must still treat as the degeneracies they are. Oracle: the axis-aligned
// scene's mesh, per receiver the same number of faces (polygon ids are kept by the rotation).
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "robustness/robustness_support.h"
#include "scene/builtin.h"

namespace penumbra::testing {
namespace {

std::vector<long> faces_per_receiver(const Scene& s) {
  MeshingOptions o;
  o.threads = 1;
  const DiscontinuityMesh dm = build_discontinuity_mesh(s, o, nullptr);
  std::vector<long> out;
  for (const ReceiverRecord& r : dm.receivers()) out.push_back(long(r.mesh->bounded_faces().size()));
  return out;
}

// The parallel-edge E_eEE wedges (eeee_parallel_wedges) through a point y where a third edge
// crosses the scene edge's line outside it: none, whatever the rounding of the rotation (a
// rounding-size sine of y's ray with the light edge made a wedge over the whole light edge, 14
// faces more at 0.5 rad).
TEST(RotatedFurniture, TwoDesksRotatedAboutTheVerticalMeshAsAxisAligned) {
  const Scene base = make_builtin_scene("2desks");
  const std::vector<long> want = faces_per_receiver(base);
  const Bounds3 bb = base.bounds();
  const Vec3 c(0.5 * (bb.lo.x() + bb.hi.x()), 0.5 * (bb.lo.y() + bb.hi.y()), 0);
  for (double angle : {0.5, 0.37}) {
    SCOPED_TRACE(angle);
    const Eigen::Affine3d xf = Eigen::Translation3d(c) * Eigen::AngleAxisd(angle, Vec3::UnitZ()) * Eigen::Translation3d(-c);
    const std::vector<long> got = faces_per_receiver(transformed_scene(base, xf));
    ASSERT_EQ(got.size(), want.size());
    long total_want = 0, total_got = 0;
    for (size_t i = 0; i < want.size(); ++i) {
      EXPECT_EQ(got[i], want[i]) << "receiver mesh " << i;
      total_want += want[i], total_got += got[i];
    }
    EXPECT_EQ(total_got, total_want);
  }
}

}  // namespace
}  // namespace penumbra::testing
