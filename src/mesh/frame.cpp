// ReceiverFrame construction (see frame.h) and the surface-type names (generator.h).
#include "mesh/frame.h"

#include "mesh/generator.h"

namespace penumbra {

ReceiverFrame ReceiverFrame::for_polygon(const std::vector<Vec3>& vertices, const Vec3& normal) {
  ReceiverFrame f;
  f.normal = normal.normalized();
  f.origin = vertices.empty() ? Vec3::Zero() : vertices[0];
  Vec3 best = Vec3::Zero();
  for (size_t i = 0; i < vertices.size(); ++i) {
    Vec3 d = vertices[(i + 1) % vertices.size()] - vertices[i];
    d -= d.dot(f.normal) * f.normal;
    if (d.squaredNorm() > best.squaredNorm()) best = d;
  }
  if (best.squaredNorm() == 0.0) best = f.normal.unitOrthogonal();
  f.u = best.normalized();
  f.v = f.normal.cross(f.u).normalized();
  return f;
}

std::string_view to_string(SurfaceType t) {
  switch (t) {
    case SurfaceType::D0Contact:
      return "D0Contact";
    case SurfaceType::EmitterVertexEdge:
      return "EmitterVertexEdge";
    case SurfaceType::EmitterEdgeVertex:
      return "EmitterEdgeVertex";
    case SurfaceType::NonEmitterEV:
      return "NonEmitterEV";
    case SurfaceType::EeEE:
      return "EeEE";
    case SurfaceType::EEE:
      return "EEE";
    case SurfaceType::EmitterPlane:
      return "EmitterPlane";
    case SurfaceType::PolygonBoundary:
      return "PolygonBoundary";
  }
  return "?";
}

}  // namespace penumbra
