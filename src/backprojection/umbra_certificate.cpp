// The one-blocker umbra certificate (umbra_certificate.h).
#include "backprojection/umbra_certificate.h"

#include <algorithm>
#include <vector>

namespace penumbra {

namespace {

// P hides every emitter vertex from q (the test of the header, with margins).
bool hides_emitter(const Scene& scene, const Polygon& P, const Emitter& em, const Vec3& q, double tol) {
  const double sq = P.normal.dot(q) - P.offset;
  if (!(std::abs(sq) > tol)) return false;
  const size_t n = P.vertices.size();
  // Convex: every turn strictly the same way about P's normal (its vertices run counter-clockwise).
  for (size_t i = 0; i < n; ++i) {
    const Vec3 &a = scene.vertices[P.vertices[i]], &b = scene.vertices[P.vertices[(i + 1) % n]],
               &c = scene.vertices[P.vertices[(i + 2) % n]];
    if (!((b - a).cross(c - b).dot(P.normal) > tol * (b - a).norm())) return false;
  }
  for (const Vec3& v : em.vertices) {
    const double sv = P.normal.dot(v) - P.offset;
    if (!(sq > 0 ? sv < -tol : sv > tol)) return false;
    const Vec3 x = q + (sq / (sq - sv)) * (v - q);  // where the segment q -> v crosses P's plane
    for (size_t i = 0; i < n; ++i) {
      const Vec3 &a = scene.vertices[P.vertices[i]], &b = scene.vertices[P.vertices[(i + 1) % n]];
      const Vec3 ab = b - a;
      if (!(ab.cross(x - a).dot(P.normal) > tol * ab.norm())) return false;
    }
  }
  return true;
}

}  // namespace

bool umbra_by_one_blocker(const Scene& scene, const RayTracer& tracer, EmitterId k, const Vec3& q, double tol) {
  const Emitter& em = scene.emitters[k];
  if (!(em.normal.dot(q) - em.offset > tol)) return false;
  Vec3 centroid = Vec3::Zero();
  for (const Vec3& v : em.vertices) centroid += v;
  centroid /= double(em.vertices.size());
  std::vector<PolygonId> tried;
  auto try_towards = [&](const Vec3& target) {
    const Hit h = tracer.intersect(q, target - q, 1e-6, 1.0);
    if (!h.hit || h.polygon < 0 || std::find(tried.begin(), tried.end(), h.polygon) != tried.end()) return false;
    tried.push_back(h.polygon);
    return hides_emitter(scene, scene.polygons[h.polygon], em, q, tol);
  };
  if (try_towards(centroid)) return true;
  for (const Vec3& v : em.vertices)
    if (try_towards(v)) return true;
  return false;
}

}  // namespace penumbra
