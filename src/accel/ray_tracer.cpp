#include "accel/ray_tracer.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "geometry/polygon.h"

namespace penumbra {

struct RayTracer::EmbreeState {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  ~EmbreeState() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

Vec3 offset_ray_origin(const Vec3& p, const Vec3& n, const Vec3& w, const Vec3& p_error) {
  const double d = n.cwiseAbs().dot(p_error);
  Vec3 offset = d * n;
  if (w.dot(n) < 0) offset = -offset;
  Vec3 po = p + offset;
  for (int k = 0; k < 3; ++k) {  // round away from p
    if (offset[k] > 0)
      po[k] = std::nextafter(po[k], std::numeric_limits<double>::infinity());
    else if (offset[k] < 0)
      po[k] = std::nextafter(po[k], -std::numeric_limits<double>::infinity());
  }
  return po;
}

RayTracer::RayTracer(const Scene& scene) : scene_(scene), embree_(std::make_unique<EmbreeState>()), bvh_(scene) {
  // The polygons' bounds, not the scene's: emitters are not in the Embree scene, so the rounding
  // of every ray query does not depend on where the lights are (a moving light, paper §5.2,
  // reuses one tracer and one set of primary hits).
  Bounds3 b;
  for (const Polygon& p : scene.polygons)
    for (VertexId v : p.vertices) b.extend(scene.vertices[v]);
  if (!b.empty()) {
    center_ = b.center();
    extent_ = std::max(b.extent(), 1e-30);
  }
  // Triangulate every polygon (ear clipping; non-convex allowed), keeping triangle -> polygon.
  for (PolygonId p = 0; p < static_cast<PolygonId>(scene.polygons.size()); ++p) {
    const Polygon& poly = scene.polygons[p];
    std::vector<Vec3> pts;
    pts.reserve(poly.vertices.size());
    for (VertexId v : poly.vertices) pts.push_back(scene.vertices[v]);
    for (const auto& t : triangulate_polygon(pts, poly.normal)) {
      triangles_.push_back({poly.vertices[t[0]], poly.vertices[t[1]], poly.vertices[t[2]]});
      tri_polygon_.push_back(p);
    }
  }

  embree_->device = rtcNewDevice("verbose=0");
  if (!embree_->device) throw std::runtime_error("Embree: cannot create a device");
  embree_->scene = rtcNewScene(embree_->device);
  rtcSetSceneFlags(embree_->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(embree_->scene, RTC_BUILD_QUALITY_HIGH);
  if (!triangles_.empty()) {
    RTCGeometry geom = rtcNewGeometry(embree_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    float* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                            3 * sizeof(float), scene.vertices.size()));
    for (size_t v = 0; v < scene.vertices.size(); ++v)
      for (int k = 0; k < 3; ++k) vb[3 * v + k] = static_cast<float>(scene.vertices[v][k] - center_[k]);
    unsigned* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                  3 * sizeof(unsigned), triangles_.size()));
    for (size_t t = 0; t < triangles_.size(); ++t)
      for (int k = 0; k < 3; ++k) ib[3 * t + k] = static_cast<unsigned>(triangles_[t][k]);
    rtcCommitGeometry(geom);
    rtcAttachGeometry(embree_->scene, geom);
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(embree_->scene);
  const RTCError err = rtcGetDeviceError(embree_->device);
  if (err != RTC_ERROR_NONE) throw std::runtime_error("Embree: scene build failed (error " + std::to_string(err) + ")");
}

RayTracer::~RayTracer() = default;

namespace {
void fill_ray(RTCRay& r, const Vec3& o, const Vec3& d, double tnear, double tfar) {
  r.org_x = static_cast<float>(o.x());
  r.org_y = static_cast<float>(o.y());
  r.org_z = static_cast<float>(o.z());
  r.dir_x = static_cast<float>(d.x());
  r.dir_y = static_cast<float>(d.y());
  r.dir_z = static_cast<float>(d.z());
  r.tnear = static_cast<float>(std::max(0.0, tnear));
  r.tfar = static_cast<float>(tfar);
  r.mask = 0xFFFFFFFFu;
  r.flags = 0;
  r.time = 0;
  r.id = 0;
}
}  // namespace

Hit RayTracer::intersect(const Vec3& origin, const Vec3& dir, double tnear, double tfar) const {
  Hit h;
  if (!(tnear <= tfar) || triangles_.empty()) return h;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  fill_ray(rh.ray, origin - center_, dir, tnear, tfar);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(embree_->scene, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return h;
  h.hit = true;
  h.polygon = tri_polygon_[rh.hit.primID];
  const Polygon& poly = scene_.polygons[h.polygon];
  h.normal = poly.normal;
  double t = rh.ray.tfar;
  // Recompute t in double against the polygon's plane (Embree's is single precision).
  const double nd = poly.normal.dot(dir);
  if (std::abs(nd) > 1e-9 * dir.norm()) {
    const double tp = (poly.offset - poly.normal.dot(origin)) / nd;
    if (std::isfinite(tp) && std::abs(tp - t) <= 1e-3 * (std::abs(t) + extent_ / std::max(dir.norm(), 1e-300))) t = tp;
  }
  h.t = t;
  h.point = origin + t * dir;
  return h;
}

bool RayTracer::occluded(const Vec3& origin, const Vec3& dir, double tnear, double tfar) const {
  if (!(tnear <= tfar) || triangles_.empty()) return false;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay r;
  fill_ray(r, origin - center_, dir, tnear, tfar);
  rtcOccluded1(embree_->scene, &ctx, &r);
  return r.tfar == -std::numeric_limits<float>::infinity();
}

Vec3 RayTracer::point_error(const Vec3& p) const {
  // Embree sees vertices rounded to float relative to center_ (error <= 2^-24 |v - c| per
  // coordinate) and intersects in float; 32 ulps of the larger of |p - c| and half the scene
  // size covers both with margin.
  constexpr double kUlp = 1.0 / 16777216.0;  // 2^-24
  Vec3 e;
  for (int k = 0; k < 3; ++k) e[k] = 32 * kUlp * (std::abs(p[k] - center_[k]) + 0.5 * extent_);
  return e;
}

Vec3 RayTracer::offset_ray_origin(const Vec3& p, const Vec3& n, const Vec3& w) const {
  return penumbra::offset_ray_origin(p, n, w, point_error(p));
}

namespace {
double cross2(const Vec2& o, const Vec2& a, const Vec2& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}
// Andrew's monotone chain: indices of the convex hull, counter-clockwise, collinear points dropped.
std::vector<int> convex_hull_2d(const std::vector<Vec2>& pts) {
  const int n = static_cast<int>(pts.size());
  std::vector<int> idx(n);
  for (int k = 0; k < n; ++k) idx[k] = k;
  std::sort(idx.begin(), idx.end(), [&](int a, int b) {
    return pts[a].x() < pts[b].x() || (pts[a].x() == pts[b].x() && pts[a].y() < pts[b].y());
  });
  if (n < 3) return idx;
  std::vector<int> h(2 * n);
  int k = 0;
  for (int i = 0; i < n; ++i) {
    while (k >= 2 && cross2(pts[h[k - 2]], pts[h[k - 1]], pts[idx[i]]) <= 0) --k;
    h[k++] = idx[i];
  }
  for (int i = n - 2, t = k + 1; i >= 0; --i) {
    while (k >= t && cross2(pts[h[k - 2]], pts[h[k - 1]], pts[idx[i]]) <= 0) --k;
    h[k++] = idx[i];
  }
  h.resize(std::max(0, k - 1));
  return h;
}
}  // namespace

ConvexRegion RayTracer::pyramid_region(const Vec3& apex, const std::vector<Vec3>& base) const {
  ConvexRegion region;
  region.box.extend(apex);
  for (const Vec3& q : base) region.box.extend(q);
  const Vec3 nv = newell_vector(base);
  if (!(nv.norm() > 0)) return region;  // degenerate base: the box alone (conservative)
  const Vec3 nb = nv.normalized();
  Vec3 c = Vec3::Zero();
  for (const Vec3& q : base) c += q;
  c /= static_cast<double>(base.size());
  const double h = nb.dot(apex - c);
  const bool flat = std::abs(h) <= 1e-9 * extent_;

  DropAxisFrame frame(nb);
  std::vector<Vec3> pts = base;
  if (flat) pts.push_back(apex);
  std::vector<Vec2> p2;
  for (const Vec3& q : pts) p2.push_back(frame.to2(q));
  const std::vector<int> hull = convex_hull_2d(p2);  // CCW about nb
  if (hull.size() < 3) return region;
  Vec3 inner = Vec3::Zero();  // strictly inside the hull: orients the side planes
  for (int k : hull) inner += pts[k];
  inner /= static_cast<double>(hull.size());
  if (flat) {
    region.planes.push_back({nb, nb.dot(c)});
    region.planes.push_back({-nb, -nb.dot(c)});
  } else {
    const Vec3 away = h > 0 ? Vec3(-nb) : nb;  // base plane, outward = away from the apex
    region.planes.push_back({away, away.dot(c)});
  }
  for (size_t k = 0; k < hull.size(); ++k) {
    const Vec3& q0 = pts[hull[k]];
    const Vec3& q1 = pts[hull[(k + 1) % hull.size()]];
    Vec3 m = flat ? Vec3((q1 - q0).cross(nb)) : Vec3((q1 - q0).cross(apex - q0));
    const double len = m.norm();
    if (!(len > 0)) continue;
    m /= len;
    if (m.dot(inner - q0) > 0) m = -m;  // outward
    region.planes.push_back({m, m.dot(q0)});
  }
  return region;
}

void RayTracer::polygons_in_pyramid(const Vec3& apex, const std::vector<Vec3>& base, std::vector<PolygonId>& out,
                                    PyramidQueryStats* stats) const {
  out.clear();
  bvh_.query(pyramid_region(apex, base), 1e-9 * extent_, out, stats);
}

}  // namespace penumbra
