// Ray casting over the scene polygons with Embree 3, and the blocker search of the explicit
// backprojection (paper §4). Emitters are not blockers and are not in the Embree scene.
//
// Polygons (convex or not) are triangulated by ear clipping (geometry/polygon.h) and handed to
// one Embree triangle geometry; a table maps each triangle back to its PolygonId. Embree works in
// single precision, so vertices are stored relative to the polygons' bounding-box centre (halving
// the magnitudes it rounds) and the scene is built with RTC_SCENE_FLAG_ROBUST (watertight
// traversal). A hit's t and point are then recomputed in double against the hit polygon's plane,
// so Hit::point lies on that plane to double precision.
//
// Each RayTracer owns its device and scene (no global state). intersect/occluded and
// polygons_in_pyramid are const and thread-safe (Embree queries on a committed scene; the BVH is
// read-only), callable from TBB workers.
#pragma once
#include <memory>
#include <vector>

#include "accel/polygon_bvh.h"
#include "geometry/vec.h"
#include "scene/scene.h"

namespace penumbra {

struct Hit {
  bool hit = false;
  double t = std::numeric_limits<double>::infinity();
  PolygonId polygon = -1;
  Vec3 point = Vec3::Zero();
  Vec3 normal = Vec3::Zero();  // geometric: the hit polygon's normal as stored (not flipped to the ray)
};

// pbrt-v4's OffsetRayOrigin: move p along +-n (towards the side w points to) by the projection of
// the error box p_error onto n, then round the result away from p, so a ray leaving p in
// direction w cannot re-hit the surface p lies on because of rounding.
Vec3 offset_ray_origin(const Vec3& p, const Vec3& n, const Vec3& w, const Vec3& p_error);

class RayTracer {
 public:
  explicit RayTracer(const Scene& scene);
  ~RayTracer();
  RayTracer(const RayTracer&) = delete;
  RayTracer& operator=(const RayTracer&) = delete;

  // Nearest hit with t in [tnear, tfar] along origin + t dir (dir need not be unit).
  Hit intersect(const Vec3& origin, const Vec3& dir, double tnear, double tfar) const;
  // Any hit with t in [tnear, tfar].
  bool occluded(const Vec3& origin, const Vec3& dir, double tnear, double tfar) const;

  // Error bound of a point on a scene surface as seen by Embree (single precision relative to
  // the scene centre, plus its intersection error), for offset_ray_origin.
  Vec3 point_error(const Vec3& p) const;
  // offset_ray_origin(p, n, w, point_error(p)).
  Vec3 offset_ray_origin(const Vec3& p, const Vec3& n, const Vec3& w) const;

  // Blocker search: clears `out`, then fills it with every polygon that may intersect the convex
  // hull of apex and the base points (in increasing id order). Conservative (no false negatives):
  // a polygon is left out only when a plane of that hull (pushed outwards by 1e-9 of the scene
  // size) has all its vertices strictly outside, found with a BVH over polygon boxes
  // (accel/polygon_bvh.h). `stats`, when given, is incremented.
  void polygons_in_pyramid(const Vec3& apex, const std::vector<Vec3>& base, std::vector<PolygonId>& out,
                           PyramidQueryStats* stats = nullptr) const;

  // The convex region used by polygons_in_pyramid (exposed for tests and for callers that want
  // to reuse it): the planes of the hull of apex + base, outward normals.
  ConvexRegion pyramid_region(const Vec3& apex, const std::vector<Vec3>& base) const;

  const Scene& scene() const { return scene_; }
  // Triangle -> polygon map of the Embree geometry (for tests and statistics).
  const std::vector<PolygonId>& triangle_polygons() const { return tri_polygon_; }
  const std::vector<std::array<VertexId, 3>>& triangles() const { return triangles_; }
  double scene_extent() const { return extent_; }

 private:
  struct EmbreeState;
  const Scene& scene_;
  std::unique_ptr<EmbreeState> embree_;
  std::vector<PolygonId> tri_polygon_;
  std::vector<std::array<VertexId, 3>> triangles_;
  Vec3 center_ = Vec3::Zero();
  double extent_ = 1.0;
  PolygonBvh bvh_;
};

}  // namespace penumbra
