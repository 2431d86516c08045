// The office scenes' default cameras frame the furniture: every vertex of every desk top and
// chair seat projects inside a square image (and a 4:3 one), with a margin of 2 % of the
// half-width, and the view looks down at the floor where the shadows fall.
#include <gtest/gtest.h>

#include <cmath>

#include "scene/builtin.h"
#include "test_paths.h"

namespace penumbra {
namespace {

// Image coordinates in [-1, 1] of p seen by camera c (aspect = width / height); false behind it.
bool project(const Camera& c, double aspect, const Vec3& p, Vec2& out) {
  const Vec3 f = (c.target - c.eye).normalized(), r = f.cross(c.up).normalized(), u = r.cross(f);
  const Vec3 d = p - c.eye;
  const double z = d.dot(f);
  if (z <= 0) return false;
  const double t = std::tan(0.5 * c.fov_deg * M_PI / 180);
  out = Vec2(d.dot(r) / z / (t * aspect), d.dot(u) / z / t);
  return true;
}

class OfficeCamera : public ::testing::TestWithParam<const char*> {};
TEST_P(OfficeCamera, FramesDesksAndChairs) {
  const Scene s = make_builtin_scene(GetParam());
  const Camera& c = s.cameras.front();
  int checked = 0;
  for (const Object& o : s.objects) {
    const std::string& n = o.name;
    const bool furniture =
        n.size() >= 8 && (n.compare(n.size() - 8, 8, "desk-top") == 0 || n.find("chair-seat") != std::string::npos);
    if (!furniture) continue;
    for (PolygonId p : o.polygons)
      for (VertexId v : s.polygons[p].vertices)
        for (double aspect : {1.0, 4.0 / 3.0}) {
          Vec2 q;
          ASSERT_TRUE(project(c, aspect, s.vertices[v], q)) << n;
          EXPECT_LE(std::abs(q.x()), 0.98)
              << GetParam() << ": " << n << " leaves the image sideways (aspect " << aspect << ")";
          EXPECT_LE(std::abs(q.y()), 0.98)
              << GetParam() << ": " << n << " leaves the image vertically (aspect " << aspect << ")";
          ++checked;
        }
  }
  EXPECT_GT(checked, 16);
  EXPECT_LT(c.target.z(), c.eye.z());  // looking down at the floor and the furniture's shadows
}
INSTANTIATE_TEST_SUITE_P(Builtin, OfficeCamera,
                         ::testing::Values("desk", "desk-chair", "2desks", "2desks-2chairs", "office-4"),
                         testing::SceneParamName());

}  // namespace
}  // namespace penumbra
