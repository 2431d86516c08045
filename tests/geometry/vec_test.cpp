// angle_between (geometry/vec.h) is atan2(|a x b|, a . b), NOTES §4: accurate to a few ulps at
// every angle, where acos of the normalized dot product loses all digits near 0 and pi.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "geometry/vec.h"

namespace penumbra {
namespace {

TEST(Vec, AngleBetweenIsAccurateNearZeroAndPi) {
  for (double theta : {1e-12, 1e-9, 1e-6, 1e-3, 0.5, M_PI / 2, 2.0, M_PI - 1e-3, M_PI - 1e-6, M_PI - 1e-9}) {
    const Vec3 a(2, 0, 0), b(3 * std::cos(theta), 3 * std::sin(theta), 0);
    // A few ulps of theta itself (relative for small angles, where acos would return 0).
    EXPECT_NEAR(angle_between(a, b), theta, 4 * std::numeric_limits<double>::epsilon() * theta) << theta;
    EXPECT_NEAR(angle_between(b, a), theta, 1e-15) << "symmetric";
  }
  EXPECT_EQ(angle_between(Vec3::UnitX(), Vec3::UnitX()), 0.0);
  EXPECT_EQ(angle_between(Vec3::UnitZ(), -Vec3::UnitZ()), M_PI);
}

}  // namespace
}  // namespace penumbra
