#include <gtest/gtest.h>
#include "geometry/vec.h"
TEST(Smoke, AngleBetween) {
  EXPECT_NEAR(penumbra::angle_between(penumbra::Vec3::UnitX(), penumbra::Vec3::UnitY()), M_PI / 2, 1e-15);
}
