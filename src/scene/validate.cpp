// Scene invariants (see validate.h). Tolerances are relative to the scene's bounding-box
// diagonal; the checks are linear in the scene size.
#include "scene/validate.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace penumbra {

std::vector<std::string> scene_invariant_violations(const Scene& s, size_t limit) {
  std::vector<std::string> out;
  auto bad = [&](const std::string& what) {
    if (out.size() < limit) out.push_back(what);
  };
  const double diag = std::max(s.bounds().extent(), 1e-300);
  const int nv = static_cast<int>(s.vertices.size()), ne = static_cast<int>(s.edges.size());
  const int np = static_cast<int>(s.polygons.size()), no = static_cast<int>(s.objects.size());
  for (int v = 0; v < nv; ++v)
    if (!finite(s.vertices[v])) bad("vertex " + std::to_string(v) + " not finite");
  std::vector<int> uses(ne, 0);
  for (int p = 0; p < np; ++p) {
    const Polygon& poly = s.polygons[p];
    const std::string at = "polygon " + std::to_string(p) + ": ";
    const size_t k = poly.vertices.size();
    if (k < 3) bad(at + "fewer than 3 vertices");
    if (poly.edges.size() != k) bad(at + "edge count differs from vertex count");
    if (poly.object < 0 || poly.object >= no) {
      bad(at + "object id out of range");
      continue;
    }
    const auto& ops = s.objects[poly.object].polygons;
    if (std::find(ops.begin(), ops.end(), p) == ops.end()) bad(at + "not listed by its object");
    if (std::abs(poly.normal.norm() - 1) > 1e-12) bad(at + "normal not unit");
    Vec3 newell = Vec3::Zero();
    for (size_t i = 0; i < k && i < poly.edges.size(); ++i) {
      const VertexId a = poly.vertices[i], b = poly.vertices[(i + 1) % k];
      if (a < 0 || a >= nv || b < 0 || b >= nv) {
        bad(at + "vertex id out of range");
        break;
      }
      newell += (s.vertices[a] - s.vertices[poly.vertices[0]]).cross(s.vertices[b] - s.vertices[poly.vertices[0]]);
      if (std::abs(poly.normal.dot(s.vertices[a]) - poly.offset) > 1e-6 * diag) bad(at + "vertex off its plane");
      const EdgeId e = poly.edges[i];
      if (e < 0 || e >= ne) {
        bad(at + "edge id out of range");
        continue;
      }
      ++uses[e];
      const Edge& edge = s.edges[e];
      if (edge.v0 != std::min(a, b) || edge.v1 != std::max(a, b))
        bad(at + "edge " + std::to_string(e) + " does not join its vertices");
      if (edge.object != poly.object) bad(at + "edge " + std::to_string(e) + " of another object");
      if (std::find(edge.polygons.begin(), edge.polygons.end(), p) == edge.polygons.end())
        bad(at + "edge " + std::to_string(e) + " does not list the polygon");
    }
    if (std::abs(0.5 * newell.norm() - poly.area) > 1e-9 * std::max(poly.area, diag * diag * 1e-12))
      bad(at + "area mismatch");
    if (newell.dot(poly.normal) <= 0) bad(at + "normal against the vertex order");
  }
  for (int e = 0; e < ne; ++e) {
    const Edge& edge = s.edges[e];
    if (!(edge.v0 < edge.v1)) bad("edge " + std::to_string(e) + ": v0 >= v1");
    if (edge.polygons.empty()) bad("edge " + std::to_string(e) + ": no polygons");
    if (static_cast<int>(edge.polygons.size()) != uses[e])
      bad("edge " + std::to_string(e) + ": polygon list differs from use");
  }
  for (int o = 0; o < no; ++o)
    for (PolygonId p : s.objects[o].polygons)
      if (p < 0 || p >= np || s.polygons[p].object != o) bad("object " + std::to_string(o) + ": bad polygon list");
  for (size_t i = 0; i < s.emitters.size(); ++i) {
    const Emitter& e = s.emitters[i];
    const std::string at = "emitter " + std::to_string(i) + ": ";
    if (e.vertices.size() < 3) bad(at + "fewer than 3 vertices");
    for (int l = 0; l < e.loops(); ++l)
      if (e.loop_end(l) - e.loop_begin(l) < 3) bad(at + "loop " + std::to_string(l) + " with fewer than 3 vertices");
    if (std::abs(e.normal.norm() - 1) > 1e-12) bad(at + "normal not unit");
    for (const Vec3& v : e.vertices)
      if (std::abs(e.normal.dot(v) - e.offset) > 1e-6 * diag) bad(at + "vertex off its plane");
    if (!(e.area > 0)) bad(at + "no area");
    if (!(e.radiance >= 0).all() || !(e.radiance > 0).any()) bad(at + "no radiance");
  }
  if (s.cameras.empty()) bad("no camera");
  return out;
}

}  // namespace penumbra
