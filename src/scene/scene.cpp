#include "scene/scene.h"

#include "geometry/irradiance.h"

namespace penumbra {

RGB irradiance_from_emitter(const Emitter& emitter, const Vec3& P, const Vec3& n) {
  if (emitter.hole_begin.empty())
    return emitter.radiance * emitter_irradiance_factor(emitter.vertices, emitter.normal, emitter.offset, P, n);
  if (!(emitter.normal.dot(P) - emitter.offset > 0)) return RGB::Zero();
  // Eq. 1 is linear in the region's boundary: F(outer) minus F of each hole.
  PolygonWithHoles r{emitter.outer(), {}};
  for (int l = 1; l < emitter.loops(); ++l) r.holes.push_back(emitter.loop(l));
  return emitter.radiance * polygon_irradiance_factor(r, P, n);
}

Bounds3 Scene::bounds() const {
  Bounds3 b;
  for (const Polygon& p : polygons)
    for (VertexId v : p.vertices) b.extend(vertices[v]);
  for (const Emitter& e : emitters)
    for (const Vec3& v : e.vertices) b.extend(v);
  return b;
}

const Camera* Scene::camera(const std::string& name) const {
  for (const Camera& c : cameras)
    if (c.name == name) return &c;
  return nullptr;
}

}  // namespace penumbra
