#include "backprojection/instance.h"

#include <algorithm>
#include <iomanip>
#include <sstream>

#include "geometry/irradiance.h"
#include "geometry/polygon.h"
#include "geometry/predicates.h"

namespace penumbra {

namespace {

// Rotate to the lexicographically smallest rotation of the element sequence.
void rotate_min(BpLoop& loop) {
  auto& v = loop.vertices;
  const size_t n = v.size();
  if (n < 2) return;
  size_t best = 0;
  for (size_t s = 1; s < n; ++s) {
    for (size_t k = 0; k < n; ++k) {
      const BpElement& x = v[(s + k) % n].element;
      const BpElement& y = v[(best + k) % n].element;
      if (x < y) {
        best = s;
        break;
      }
      if (y < x) break;
    }
  }
  std::rotate(v.begin(), v.begin() + static_cast<long>(best), v.end());
}

std::string loop_text(const BpLoop& loop) {
  std::string s = "(";
  for (size_t k = 0; k < loop.vertices.size(); ++k) {
    if (k) s += ' ';
    s += to_string(loop.vertices[k].element);
  }
  return s + ")";
}

std::string polygon_text(const BpPolygon& p) {
  std::string s = loop_text(p.outer);
  for (const BpLoop& h : p.holes) s += " -" + loop_text(h);
  return s;
}

std::string fmt(double x) {
  std::ostringstream o;
  o << std::setprecision(10) << x;
  return o.str();
}

}  // namespace

void canonicalize(BackprojectionInstance& inst) {
  for (BpPolygon& p : inst.polygons) {
    rotate_min(p.outer);
    for (BpLoop& h : p.holes) rotate_min(h);
    std::sort(p.holes.begin(), p.holes.end(),
              [](const BpLoop& a, const BpLoop& b) { return loop_text(a) < loop_text(b); });
  }
  std::sort(inst.polygons.begin(), inst.polygons.end(),
            [](const BpPolygon& a, const BpPolygon& b) { return polygon_text(a) < polygon_text(b); });
}

std::string BackprojectionInstance::signature() const {
  BackprojectionInstance c = *this;
  canonicalize(c);
  std::string s = "emitter " + std::to_string(emitter) + ":";
  if (c.polygons.empty()) return s + " empty";
  for (const BpPolygon& p : c.polygons) s += " {" + polygon_text(p) + "}";
  return s;
}

bool BackprojectionInstance::full(const Emitter& e) const {
  if (!e.hole_begin.empty()) return signature() == full_instance(emitter, e).signature();
  if (polygons.size() != 1 || !polygons[0].holes.empty()) return false;
  const auto& v = polygons[0].outer.vertices;
  const size_t n = e.vertices.size();
  if (v.size() != n || n == 0) return false;
  size_t start = 0;
  while (start < n && !(v[start].element == BpElement::emitter_vertex(0))) ++start;
  if (start == n) return false;
  for (size_t k = 0; k < n; ++k)
    if (!(v[(start + k) % n].element == BpElement::emitter_vertex(static_cast<int>(k)))) return false;
  return true;
}

bool same_combinatorics(const BackprojectionInstance& a, const BackprojectionInstance& b) {
  return a.emitter == b.emitter && a.signature() == b.signature();
}

BackprojectionInstance full_instance(EmitterId id, const Emitter& e) {
  BackprojectionInstance inst;
  inst.emitter = id;
  BpPolygon p;
  for (int l = 0; l < e.loops(); ++l) {
    BpLoop& loop = l == 0 ? p.outer : p.holes.emplace_back();
    for (int k = e.loop_begin(l); k < e.loop_end(l); ++k)
      loop.vertices.push_back({e.vertices[size_t(k)], BpElement::emitter_vertex(k)});
  }
  inst.polygons.push_back(std::move(p));
  return inst;
}

std::string validate(const BackprojectionInstance& inst, const Scene& scene, const Vec3& P, double tol) {
  if (inst.emitter < 0 || inst.emitter >= static_cast<EmitterId>(scene.emitters.size())) return "bad emitter id";
  const Emitter& em = scene.emitters[inst.emitter];
  const size_t m = em.vertices.size();
  double size = 0;
  for (const Vec3& v : em.vertices) size = std::max(size, (v - em.vertices[0]).norm());
  const double eps = tol * std::max(size, 1e-300);
  const double dist_scale = std::max(size, (P - em.vertices[0]).norm());
  auto where = [](const BpVertex& v) {
    std::ostringstream o;
    o << to_string(v.element) << " at (" << v.position.x() << ", " << v.position.y() << ", " << v.position.z() << ")";
    return o.str();
  };
  auto on_emitter_edge = [&](int a, const Vec3& x) {
    if (a < 0 || a >= static_cast<int>(m)) return false;
    const Vec3 p0 = em.vertices[a], p1 = em.vertices[size_t(em.next(a))];
    const Vec3 d = p1 - p0;
    const double t = d.dot(x - p0) / d.squaredNorm();
    return t >= -tol && t <= 1 + tol && (p0 + t * d - x).norm() <= eps;
  };
  auto on_scene_line = [&](int line, const Vec3& x) {
    if (line >= 0) {
      if (line >= static_cast<int>(scene.edges.size())) return false;
      const Vec3 a = scene.vertices[scene.edges[line].v0] - P, b = scene.vertices[scene.edges[line].v1] - P;
      const Vec3 r = x - P;
      const Vec3 mnorm = a.cross(b);
      const double len = mnorm.norm();
      if (!(len > 0)) return false;
      // On the plane (P, edge), within the wedge from P through the segment.
      if (std::abs(mnorm.dot(r)) / len > tol * dist_scale) return false;
      const double s0 = a.cross(r).dot(mnorm), s1 = r.cross(b).dot(mnorm);
      const double slack = tol * len * r.norm() * std::max(a.norm(), b.norm());
      return s0 >= -slack && s1 >= -slack;
    }
    if (is_plane_trace(line)) {
      const PolygonId p = plane_trace_polygon(line);
      if (p >= static_cast<PolygonId>(scene.polygons.size())) return false;
      const Polygon& poly = scene.polygons[p];
      return std::abs(poly.normal.dot(x) - poly.offset) <= eps;
    }
    return false;
  };
  double area = 0;
  for (size_t pi = 0; pi < inst.polygons.size(); ++pi) {
    const BpPolygon& bp = inst.polygons[pi];
    for (size_t li = 0; li <= bp.holes.size(); ++li) {
      const BpLoop& loop = li == 0 ? bp.outer : bp.holes[li - 1];
      if (loop.vertices.size() < 3) return "a loop with fewer than 3 vertices";
      std::vector<Vec3> pts;
      for (const BpVertex& v : loop.vertices) pts.push_back(v.position);
      const double signed_area = 0.5 * newell_vector(pts).dot(em.normal);
      // Slivers (an exact region narrower than double rounding, P almost on an event surface)
      // may round to zero or slightly negative area: only a clear reversal is an error.
      const double area_tol = tol * size * size;
      if (li == 0 ? signed_area < -area_tol : signed_area > area_tol)
        return li == 0 ? "outer loop not counter-clockwise about the emitter normal" : "hole not clockwise";
      area += signed_area;
      for (const BpVertex& v : loop.vertices) {
        const Vec3& x = v.position;
        if (std::abs(em.normal.dot(x) - em.offset) > eps) return where(v) + ": not on the emitter plane";
        const BpElement& e = v.element;
        switch (e.type) {
          case BpElement::Type::EmitterVertex:
            if (e.a < 0 || e.a >= static_cast<int>(m) || (em.vertices[e.a] - x).norm() > eps)
              return where(v) + ": not at its emitter vertex";
            break;
          case BpElement::Type::EmitterEdgeSceneEdge:
            if (!on_emitter_edge(e.a, x)) return where(v) + ": not on its emitter edge";
            if (!on_scene_line(e.b, x)) return where(v) + ": not on the projection of its scene edge";
            break;
          case BpElement::Type::SceneEdgeSceneEdge:
            if (!(e.a < e.b)) return where(v) + ": type 3 ids not increasing";
            if (!on_scene_line(e.a, x) || !on_scene_line(e.b, x))
              return where(v) + ": not on the projection of its scene edges";
            break;
        }
      }
    }
  }
  if (area > em.area * (1 + tol) + eps * eps) return "visible area exceeds the emitter's";
  // Inside the emitter: every vertex within the emitter polygon (2-D test in its plane).
  const DropAxisFrame fr(em.normal);
  std::vector<std::vector<Vec2>> e2(size_t(em.loops()));
  for (int l = 0; l < em.loops(); ++l)
    for (int k = em.loop_begin(l); k < em.loop_end(l); ++k) e2[size_t(l)].push_back(fr.to2(em.vertices[size_t(k)]));
  for (const BpPolygon& bp : inst.polygons)
    for (size_t li = 0; li <= bp.holes.size(); ++li)
      for (const BpVertex& v : (li == 0 ? bp.outer : bp.holes[li - 1]).vertices) {
        const Vec2 q = fr.to2(v.position);
        bool on = false;  // within eps of the boundary
        for (size_t i = 0; i < m; ++i) {
          const Vec2 a = fr.to2(em.vertices[i]), b = fr.to2(em.vertices[size_t(em.next(int(i)))]);
          const Vec2 d = b - a;
          const double t = std::clamp(d.dot(q - a) / d.squaredNorm(), 0.0, 1.0);
          if ((a + t * d - q).norm() <= eps) on = true;
        }
        bool outside = point_in_polygon(e2[0], q) == PolygonSide::Outside;
        for (size_t l = 1; l < e2.size(); ++l) outside = outside || point_in_polygon(e2[l], q) == PolygonSide::Inside;
        if (!on && outside) return where(v) + ": outside the emitter";
      }
  return "";
}

RGB irradiance(const BackprojectionInstance& inst, const Emitter& e, const Vec3& P, const Vec3& n, double* rounding) {
  if (!(e.normal.dot(P) - e.offset > 0)) return RGB::Zero();
  double f = 0;
  for (const BpPolygon& p : inst.polygons) {
    PolygonWithHoles pw;
    for (const BpVertex& v : p.outer.vertices) pw.outer.push_back(v.position);
    for (const BpLoop& h : p.holes) {
      pw.holes.emplace_back();
      for (const BpVertex& v : h.vertices) pw.holes.back().push_back(v.position);
    }
    f += polygon_irradiance_factor(pw, P, n, rounding);
  }
  return e.radiance * f;
}

nlohmann::json to_json(const BackprojectionInstance& inst) {
  auto loop_json = [](const BpLoop& l) {
    nlohmann::json a = nlohmann::json::array();
    for (const BpVertex& v : l.vertices)
      a.push_back({{"position", {v.position.x(), v.position.y(), v.position.z()}},
                   {"element",
                    {{"type", static_cast<int>(v.element.type)},
                     {"a", v.element.a},
                     {"b", v.element.b},
                     {"text", to_string(v.element)}}}});
    return a;
  };
  nlohmann::json polys = nlohmann::json::array();
  for (const BpPolygon& p : inst.polygons) {
    nlohmann::json holes = nlohmann::json::array();
    for (const BpLoop& h : p.holes) holes.push_back(loop_json(h));
    polys.push_back({{"outer", loop_json(p.outer)}, {"holes", holes}});
  }
  return {{"emitter", inst.emitter}, {"signature", inst.signature()}, {"empty", inst.empty()}, {"polygons", polys}};
}

std::string describe(const BackprojectionInstance& inst, const Scene& scene) {
  std::ostringstream o;
  const bool have = inst.emitter >= 0 && inst.emitter < static_cast<EmitterId>(scene.emitters.size());
  o << "emitter " << inst.emitter;
  if (have) o << " '" << scene.emitters[inst.emitter].name << "'";
  o << ": ";
  if (inst.empty())
    o << "not visible (umbra)\n";
  else if (have && inst.full(scene.emitters[inst.emitter]))
    o << "fully visible\n";
  else
    o << inst.polygons.size() << " visible polygon(s)\n";
  auto line = [&](int l) {
    std::string s = scene_line_to_string(l);
    if (l >= 0 && l < static_cast<int>(scene.edges.size())) {
      const Edge& e = scene.edges[l];
      s += " (v" + std::to_string(e.v0) + "-v" + std::to_string(e.v1);
      if (e.object >= 0 && e.object < static_cast<int>(scene.objects.size()))
        s += " of '" + scene.objects[e.object].name + "'";
      s += ")";
    } else if (is_plane_trace(l)) {
      s += " (trace of polygon " + std::to_string(plane_trace_polygon(l)) + " on the emitter plane)";
    }
    return s;
  };
  auto loop = [&](const BpLoop& l, const char* what) {
    o << "    " << what << ", " << l.vertices.size() << " vertices:\n";
    for (const BpVertex& v : l.vertices) {
      o << "      (" << fmt(v.position.x()) << ", " << fmt(v.position.y()) << ", " << fmt(v.position.z()) << ")  "
        << to_string(v.element) << "  ";
      switch (v.element.type) {
        case BpElement::Type::EmitterVertex:
          o << "type 1: emitter vertex " << v.element.a;
          break;
        case BpElement::Type::EmitterEdgeSceneEdge:
          o << "type 2: emitter edge " << v.element.a << " x scene edge " << line(v.element.b);
          break;
        case BpElement::Type::SceneEdgeSceneEdge:
          o << "type 3: scene edge " << line(v.element.a) << " x scene edge " << line(v.element.b);
          break;
      }
      o << "\n";
    }
  };
  for (size_t k = 0; k < inst.polygons.size(); ++k) {
    o << "  polygon " << k << ":\n";
    loop(inst.polygons[k].outer, "outer (counter-clockwise about the emitter normal)");
    for (const BpLoop& h : inst.polygons[k].holes) loop(h, "hole (clockwise)");
  }
  o << "  signature: " << inst.signature() << "\n";
  return o.str();
}

}  // namespace penumbra
