// Pinhole camera: raster (0, 0) is the image's top-left corner, y down, pixel (x, y) the square
// [x, x+1) x [y, y+1) with its centre at (x + 0.5, y + 0.5) — pbrt's convention. The vertical
// field of view is fov_deg (pbrt's `fov` is the shorter image axis: the same for square and
// landscape images). Image right is forward x up, so a right-handed scene looks as pbrt-v3
// shows it after `Scale -1 1 1` (which flips its left-handed camera space).
#pragma once
#include "geometry/vec.h"
#include "scene/scene.h"

namespace penumbra {

struct Ray {
  Vec3 origin;
  Vec3 dir;  // unit
};

class PinholeCamera {
 public:
  PinholeCamera(const Camera& camera, int width, int height);
  // (x, y) in pixel units, (0, 0) the top-left corner of the image.
  Ray ray(double x, double y) const;
  // The raster position of a point in front of the eye (false, and raster untouched, when the
  // point is not in front).
  bool project(const Vec3& p, Vec2& raster) const;
  const Vec3& eye() const { return eye_; }
  const Vec3& forward() const { return forward_; }

 private:
  Vec3 eye_, forward_, right_, up_;
  double half_h_, half_w_;
  int width_, height_;
};

}  // namespace penumbra
