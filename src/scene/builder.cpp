// SceneBuilder: validation of each input polygon, per-object welding of coincident
// vertices, shared edge records with stable ids (first appearance in input order), Newell planes
// and areas, default camera, and the degenerate-but-usable warnings (repeated vertices, emitters
// facing nothing, interpenetrating objects).
#include "scene/builder.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <sstream>
#include <unordered_map>

#include "geometry/predicates.h"

namespace penumbra {
namespace {

std::string fmt(double x) {
  std::ostringstream s;
  s.precision(6);
  s << x;
  return s.str();
}

// Newell's normal: twice the vector area; exact plane normal for planar polygons, convex or not.
Vec3 newell(const std::vector<Vec3>& v) {
  Vec3 n = Vec3::Zero();
  const size_t k = v.size();
  const Vec3 c = v[0];  // translate for accuracy
  for (size_t i = 0; i < k; ++i) {
    const Vec3 a = v[i] - c, b = v[(i + 1) % k] - c;
    n += a.cross(b);
  }
  return n;
}

Bounds3 bounds_of(const std::vector<Vec3>& v) {
  Bounds3 b;
  for (const Vec3& p : v) b.extend(p);
  return b;
}

bool on_segment(const Vec2& a, const Vec2& b, const Vec2& p) {
  return std::min(a.x(), b.x()) <= p.x() && p.x() <= std::max(a.x(), b.x()) && std::min(a.y(), b.y()) <= p.y() &&
         p.y() <= std::max(a.y(), b.y());
}

// Closed segments ab and cd share a point (exact orientations).
bool segments_meet(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const int o1 = orient2d(a, b, c), o2 = orient2d(a, b, d);
  const int o3 = orient2d(c, d, a), o4 = orient2d(c, d, b);
  if (o1 * o2 < 0 && o3 * o4 < 0) return true;
  if (o1 == 0 && on_segment(a, b, c)) return true;
  if (o2 == 0 && on_segment(a, b, d)) return true;
  if (o3 == 0 && on_segment(c, d, a)) return true;
  if (o4 == 0 && on_segment(c, d, b)) return true;
  return false;
}

// Projection onto the coordinate plane most perpendicular to n (keeps orientation about n).
std::vector<Vec2> project(const std::vector<Vec3>& v, const Vec3& n) {
  int ax = 0;
  if (std::abs(n.y()) > std::abs(n[ax])) ax = 1;
  if (std::abs(n.z()) > std::abs(n[ax])) ax = 2;
  const int i = (ax + 1) % 3, j = (ax + 2) % 3;
  const bool flip = n[ax] < 0;
  std::vector<Vec2> out;
  out.reserve(v.size());
  for (const Vec3& p : v) out.emplace_back(flip ? p[j] : p[i], flip ? p[i] : p[j]);
  return out;
}

// Returns a problem description, or "" when the polygon is simple.
std::string self_intersection(const std::vector<Vec2>& p) {
  const size_t n = p.size();
  for (size_t i = 0; i < n; ++i) {
    const Vec2 &a = p[i], &b = p[(i + 1) % n], &c = p[(i + 2) % n];
    // Adjacent edges folding back on themselves (a zero-width spike).
    if (orient2d(a, b, c) == 0 && (b - a).dot(c - b) < 0)
      return "self-intersecting (edges " + std::to_string(i) + " and " + std::to_string((i + 1) % n) + " fold back)";
    for (size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;  // adjacent through the wrap-around
      if (segments_meet(a, b, p[j], p[(j + 1) % n]))
        return "self-intersecting (edges " + std::to_string(i) + " and " + std::to_string(j) + " meet)";
    }
  }
  return "";
}

struct Checked {
  std::vector<Vec3> vertices;
  Vec3 normal;
  double area;
  int dropped = 0;
};

// Validates one input polygon; returns the problem ("" if fine) and fills `out`.
std::string check_polygon(const std::vector<Vec3>& in, Checked& out) {
  for (size_t i = 0; i < in.size(); ++i)
    if (!finite(in[i])) return "vertex " + std::to_string(i) + " has a non-finite coordinate (NaN or inf)";
  if (in.size() < 3) return "fewer than 3 vertices (" + std::to_string(in.size()) + ")";
  const double size = bounds_of(in).extent();
  if (!(size > 0)) return "zero area (all vertices coincide)";
  // Drop repeated consecutive vertices (including last == first).
  out.vertices.clear();
  const double rep = 1e-9 * size;
  for (const Vec3& p : in)
    if (out.vertices.empty() || (p - out.vertices.back()).norm() > rep) out.vertices.push_back(p);
  while (out.vertices.size() > 1 && (out.vertices.back() - out.vertices.front()).norm() <= rep) out.vertices.pop_back();
  out.dropped = static_cast<int>(in.size() - out.vertices.size());
  const auto& v = out.vertices;
  if (v.size() < 3) return "fewer than 3 distinct vertices (" + std::to_string(v.size()) + " after dropping repeats)";
  Vec3 n = newell(v);
  const double area = 0.5 * n.norm();
  if (!(area > SceneBuilder::kAreaRelTol * size * size)) {
    // A figure-eight has zero Newell area: find a plane from the largest triangle to tell
    // "self-intersecting" from "zero area" (collinear).
    Vec3 best = Vec3::Zero();
    for (size_t i = 1; i < v.size(); ++i)
      for (size_t j = i + 1; j < v.size(); ++j) {
        const Vec3 c = (v[i] - v[0]).cross(v[j] - v[0]);
        if (c.norm() > best.norm()) best = c;
      }
    if (best.norm() > 2 * SceneBuilder::kAreaRelTol * size * size) {
      const std::string si = self_intersection(project(v, best));
      if (!si.empty()) return si;
    }
    return "zero area (" + fmt(area) + ")";
  }
  n /= n.norm();
  // Deviation from the best plane with normal n: half the spread of the vertices along n.
  double lo = 1e300, hi = -1e300;
  for (const Vec3& p : v) {
    lo = std::min(lo, n.dot(p - v[0]));
    hi = std::max(hi, n.dot(p - v[0]));
  }
  const double dev = 0.5 * (hi - lo);
  if (dev > SceneBuilder::kPlanarRelTol * size)
    return "not planar (a vertex is " + fmt(dev) + " from the polygon's plane, size " + fmt(size) + ")";
  const std::string si = self_intersection(project(v, n));
  if (!si.empty()) return si;
  out.normal = n;
  out.area = area;
  return "";
}

// An emitter's plane and area from its checked vertices (the normal by Newell, the offset
// through the centroid).
void set_emitter_geometry(Emitter& e, Checked&& c) {
  e.vertices = std::move(c.vertices);
  e.hole_begin.clear();
  e.normal = c.normal;
  Vec3 centroid = Vec3::Zero();
  for (const Vec3& p : e.vertices) centroid += p;
  centroid /= static_cast<double>(e.vertices.size());
  e.offset = e.normal.dot(centroid);
  e.area = c.area;
}

bool strictly_inside(const std::vector<Vec2>& poly, const Vec2& q, double tol);

// Appends the checked hole loops to an emitter whose outer loop is set: each clockwise about the
// normal, its vertices put on the emitter's plane; "" or the problem.
std::string add_emitter_holes(Emitter& e, const std::vector<std::vector<Vec3>>& holes) {
  const std::vector<Vec2> outer = project(e.vertices, e.normal);
  const double size = bounds_of(e.vertices).extent();
  for (size_t h = 0; h < holes.size(); ++h) {
    Checked c;
    const std::string problem = check_polygon(holes[h], c);
    const std::string at = "hole " + std::to_string(h) + ": ";
    if (!problem.empty()) return at + problem;
    if (std::abs(std::abs(c.normal.dot(e.normal)) - 1) > 1e-6) return at + "not in the emitter's plane";
    for (const Vec3& p : c.vertices) {
      if (std::abs(e.normal.dot(p) - e.offset) > SceneBuilder::kPlanarRelTol * size)
        return at + "not in the emitter's plane";
      if (!strictly_inside(outer, project({p}, e.normal)[0], 1e-9 * size)) return at + "not inside the outer loop";
    }
    // Disjoint from the loops so far: no edges crossing, no vertex of one inside the other.
    const std::vector<Vec2> h2 = project(c.vertices, e.normal);
    for (int l = 0; l < e.loops(); ++l) {
      const std::vector<Vec2> l2 = project(e.loop(l), e.normal);
      for (size_t i = 0; i < h2.size(); ++i)
        for (size_t j = 0; j < l2.size(); ++j) {
          const Vec2 &a = h2[i], &b = h2[(i + 1) % h2.size()], &p = l2[j], &q = l2[(j + 1) % l2.size()];
          if (orient2d(a, b, p) * orient2d(a, b, q) < 0 && orient2d(p, q, a) * orient2d(p, q, b) < 0)
            return at + "crosses the emitter's outline or another hole";
        }
      if (l > 0 &&
          (point_in_polygon(l2, h2[0]) != PolygonSide::Outside || point_in_polygon(h2, l2[0]) != PolygonSide::Outside))
        return at + "overlaps another hole";
    }
    if (c.normal.dot(e.normal) > 0) std::reverse(c.vertices.begin(), c.vertices.end());
    for (Vec3& p : c.vertices) p -= (e.normal.dot(p) - e.offset) * e.normal;
    e.hole_begin.push_back(int(e.vertices.size()));
    e.vertices.insert(e.vertices.end(), c.vertices.begin(), c.vertices.end());
    e.area -= c.area;
  }
  if (!(e.area > 0)) return "holes cover the whole emitter";
  return "";
}

// Spatial hash of welded vertices: cells of size 2 tol keyed by (object, cell); a vertex welds
// to the nearest earlier vertex of the same object within tol (so ids follow input order).
struct Welder {
  double tol, cell;
  std::vector<Vec3>& vertices;
  std::vector<ObjectId> owner;  // per vertex
  std::vector<VertexId> next;   // chain of vertices with the same key
  std::unordered_map<uint64_t, VertexId> head;
  static uint64_t key(ObjectId o, int64_t x, int64_t y, int64_t z) {
    uint64_t h = static_cast<uint64_t>(o) * 0x9E3779B97F4A7C15ull;
    h ^= static_cast<uint64_t>(x) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
    h ^= static_cast<uint64_t>(y) * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
    h ^= static_cast<uint64_t>(z) * 0x27D4EB2F165667C5ull + (h << 6) + (h >> 2);
    return h;
  }
  struct ExactKey {
    ObjectId o;
    double x, y, z;
    bool operator==(const ExactKey& k) const { return o == k.o && x == k.x && y == k.y && z == k.z; }
  };
  struct ExactHash {
    size_t operator()(const ExactKey& k) const {
      uint64_t b[3];
      std::memcpy(b, &k.x, 8);
      std::memcpy(b + 1, &k.y, 8);
      std::memcpy(b + 2, &k.z, 8);
      uint64_t h = static_cast<uint64_t>(k.o) * 0x9E3779B97F4A7C15ull;
      for (uint64_t v : b) h = (h ^ v) * 0x100000001B3ull + (h >> 29);
      return static_cast<size_t>(h ^ (h >> 32));
    }
  };
  std::unordered_map<ExactKey, VertexId, ExactHash> exact;  // bit-identical repeats: one lookup

  VertexId insert(ObjectId o, const Vec3& p) {
    const ExactKey ek{o, p.x() + 0.0, p.y() + 0.0, p.z() + 0.0};  // + 0.0: -0 == +0
    if (auto it = exact.find(ek); it != exact.end()) return it->second;
    const VertexId v = insert_near(o, p);
    exact.emplace(ek, v);
    return v;
  }

  // The ball of radius tol = cell / 2 around p meets at most 2 cells per axis: p's own cell and
  // the neighbour on the side p is nearer to.
  VertexId insert_near(ObjectId o, const Vec3& p) {
    int64_t c[3], n[3];
    for (int k = 0; k < 3; ++k) {
      const double f = p[k] / cell, fl = std::floor(f);
      // A zero tolerance (a group of faces collapsed to one point) or a cell index beyond int64
      // leaves no neighbour to weld to: only bit-identical repeats are one vertex (insert's map).
      if (!(std::abs(fl) < 0x1p62)) return append(o, p);
      c[k] = static_cast<int64_t>(fl);
      n[k] = f - fl < 0.5 ? c[k] - 1 : c[k] + 1;
    }
    VertexId best = -1;
    double bestd = tol;
    for (int m = 0; m < 8; ++m) {
      auto it = head.find(key(o, m & 1 ? n[0] : c[0], m & 2 ? n[1] : c[1], m & 4 ? n[2] : c[2]));
      if (it == head.end()) continue;
      for (VertexId v = it->second; v >= 0; v = next[v]) {
        if (owner[v] != o) continue;
        const double d = (vertices[v] - p).norm();
        if (d < bestd || (d == bestd && (best < 0 || v < best))) {
          best = v;
          bestd = d;
        }
      }
    }
    if (best >= 0) return best;
    const VertexId id = append(o, p);
    auto [it, fresh] = head.try_emplace(key(o, c[0], c[1], c[2]), id);
    next.back() = fresh ? -1 : it->second;
    it->second = id;
    return id;
  }

  VertexId append(ObjectId o, const Vec3& p) {
    const VertexId id = static_cast<VertexId>(vertices.size());
    vertices.push_back(p);
    owner.push_back(o);
    next.push_back(-1);
    return id;
  }
};

// Point strictly inside a polygon (2D), farther than tol from its boundary.
bool strictly_inside(const std::vector<Vec2>& poly, const Vec2& q, double tol) {
  const size_t n = poly.size();
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vec2 &a = poly[j], &b = poly[i];
    const Vec2 ab = b - a;
    const double t = std::clamp((q - a).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
    if ((a + t * ab - q).norm() <= tol) return false;
  }
  return point_in_polygon(poly, q) == PolygonSide::Inside;
}

}  // namespace

SceneBuilder::SceneBuilder(std::string source) : source_(std::move(source)) { scene_.source = source_; }

void SceneBuilder::fail(const std::string& where, const std::string& problem) const {
  throw InputError(source_ + ": " + (where.empty() ? "" : where + ": ") + problem);
}

std::string SceneBuilder::locate(ObjectId object, const std::string& where) const {
  if (!where.empty()) return where;
  return "object '" + scene_.objects[object].name + "' polygon " + std::to_string(polygons_per_object_[object]);
}

ObjectId SceneBuilder::add_object(const std::string& name, const RGB& reflectance, bool two_sided) {
  for (int c = 0; c < 3; ++c)
    if (!std::isfinite(reflectance[c]) || reflectance[c] < 0)
      fail("object '" + name + "'", "reflectance must be finite and >= 0");
  if ((reflectance > 1.0).any()) warn("object '" + name + "': reflectance above 1 (not energy conserving)");
  Object o;
  o.name = name;
  o.reflectance = reflectance;
  o.two_sided = two_sided;
  scene_.objects.push_back(o);
  polygons_per_object_.push_back(0);
  return static_cast<ObjectId>(scene_.objects.size() - 1);
}

void SceneBuilder::add_polygon(ObjectId object, const std::vector<Vec3>& vertices, const std::string& where) {
  if (object < 0 || object >= object_count()) throw std::logic_error("SceneBuilder: bad object id");
  const std::string at = locate(object, where);
  Checked c;
  const std::string problem = check_polygon(vertices, c);
  if (!problem.empty()) fail(at, problem);
  if (c.dropped > 0 && repeated_++ == 0) first_repeated_ = at;
  raw_.push_back({object, std::move(c.vertices), at});
  ++polygons_per_object_[object];
}

void SceneBuilder::add_polygon_lenient(ObjectId object, const std::vector<Vec3>& vertices, const std::string& where) {
  if (object < 0 || object >= object_count()) throw std::logic_error("SceneBuilder: bad object id");
  Checked c;
  const std::string problem = check_polygon(vertices, c);
  const std::string at = locate(object, where);
  if (problem.rfind("zero area", 0) == 0) {
    if (zero_area_dropped_++ == 0) first_zero_area_ = at;
    ++polygons_per_object_[object];
    return;
  }
  if (problem.rfind("not planar", 0) != 0) {
    add_polygon(object, vertices, where);
    return;
  }
  if (triangulated_++ == 0) first_triangulated_ = at + " (" + problem + ")";
  // Ear clipping in the projection onto the Newell plane.
  std::vector<Vec3> v = c.vertices;
  const Vec3 n = newell(v).normalized();
  std::vector<Vec2> q = project(v, n);
  std::vector<int> idx(v.size());
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<int>(i);
  auto cross2 = [](const Vec2& a, const Vec2& b, const Vec2& p) {
    return (b - a).x() * (p - a).y() - (b - a).y() * (p - a).x();
  };
  int guard = 0;
  while (idx.size() > 3 && guard++ < 100000) {
    bool clipped = false;
    for (size_t k = 0; k < idx.size() && !clipped; ++k) {
      const int ia = idx[(k + idx.size() - 1) % idx.size()], ib = idx[k], ic = idx[(k + 1) % idx.size()];
      if (cross2(q[ia], q[ib], q[ic]) <= 0) continue;  // reflex or flat
      bool empty = true;
      for (int j : idx) {
        if (j == ia || j == ib || j == ic) continue;
        if (cross2(q[ia], q[ib], q[j]) >= 0 && cross2(q[ib], q[ic], q[j]) >= 0 && cross2(q[ic], q[ia], q[j]) >= 0) {
          empty = false;
          break;
        }
      }
      if (!empty) continue;
      add_polygon(object, {v[ia], v[ib], v[ic]}, at + " (triangle)");
      idx.erase(idx.begin() + static_cast<long>(k));
      clipped = true;
    }
    if (!clipped) fail(at, problem + ", and it cannot be triangulated");
  }
  add_polygon(object, {v[idx[0]], v[idx[1]], v[idx[2]]}, at + " (triangle)");
}

void SceneBuilder::add_hexahedron(ObjectId object, const Vec3 (&c)[8], const std::string& where) {
  // Faces CCW seen from outside, for a right-handed corner numbering (bit0 x, bit1 y, bit2 z).
  static constexpr int kFaces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                       {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (int i = 0; i < 6; ++i) {
    const auto& f = kFaces[i];
    add_polygon(object, {c[f[0]], c[f[1]], c[f[2]], c[f[3]]},
                where.empty() ? "" : where + " face " + std::to_string(i));
  }
}

void SceneBuilder::add_box(ObjectId object, const Vec3& lo, const Vec3& hi, const std::string& where) {
  const std::string at = where.empty() ? "object '" + scene_.objects.at(object).name + "' box" : where;
  if (!finite(lo) || !finite(hi)) fail(at, "box corner has a non-finite coordinate (NaN or inf)");
  if (!(lo.array() < hi.array()).all()) fail(at, "box min must be below max on every axis (zero volume)");
  Vec3 c[8];
  for (int i = 0; i < 8; ++i) c[i] = Vec3(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  add_hexahedron(object, c, where);
}

void SceneBuilder::add_emitter(const std::string& name, const std::vector<Vec3>& vertices, const RGB& radiance,
                               const std::string& where, const std::vector<std::vector<Vec3>>& holes) {
  const std::string at = where.empty() ? "emitter '" + name + "'" : where;
  for (int k = 0; k < 3; ++k)
    if (!std::isfinite(radiance[k]) || radiance[k] < 0) fail(at, "emitter radiance must be finite and >= 0");
  if (!(radiance > 0).any()) fail(at, "emitter has no radiance (zero)");
  Checked c;
  const std::string problem = check_polygon(vertices, c);
  if (!problem.empty()) fail(at, problem);
  if (c.dropped > 0) warn(at + ": dropped " + std::to_string(c.dropped) + " repeated vertex(es)");
  Emitter e;
  e.name = name;
  set_emitter_geometry(e, std::move(c));
  const std::string hole_problem = add_emitter_holes(e, holes);
  if (!hole_problem.empty()) fail(at, hole_problem);
  e.radiance = radiance;
  scene_.emitters.push_back(std::move(e));
}

Scene with_emitter_translated(const Scene& scene, EmitterId k, const Vec3& d) {
  Scene moved = scene;
  Emitter& e = moved.emitters.at(size_t(k));
  std::vector<Vec3> v = e.outer();
  for (Vec3& p : v) p += d;
  std::vector<std::vector<Vec3>> holes;
  for (int l = 1; l < e.loops(); ++l) {
    holes.push_back(e.loop(l));
    for (Vec3& p : holes.back()) p += d;
  }
  Checked c;
  std::string problem = check_polygon(v, c);
  if (problem.empty()) {
    set_emitter_geometry(e, std::move(c));
    problem = add_emitter_holes(e, holes);
  }
  if (!problem.empty()) throw InputError(scene.source + ": emitter '" + e.name + "' moved: " + problem);
  return moved;
}

void SceneBuilder::add_camera(const Camera& camera) {
  if (!finite(camera.eye) || !finite(camera.target) || !finite(camera.up) || !std::isfinite(camera.fov_deg))
    fail("camera '" + camera.name + "'", "non-finite value");
  if ((camera.target - camera.eye).norm() <= 0) fail("camera '" + camera.name + "'", "eye and target coincide");
  if ((camera.target - camera.eye).cross(camera.up).norm() <=
      1e-12 * (camera.target - camera.eye).norm() * camera.up.norm())
    fail("camera '" + camera.name + "'", "up is parallel to the view direction (or zero)");
  if (!(camera.fov_deg > 0 && camera.fov_deg < 180))
    fail("camera '" + camera.name + "'", "fov_deg must be in (0, 180)");
  scene_.cameras.push_back(camera);
}

void SceneBuilder::warn(const std::string& message) { scene_.warnings.push_back(source_ + ": " + message); }

// Stage 1: welds the raw polygons' vertices (per object), and makes the polygons (plane, area)
// and their shared edge records, in input order so ids are stable.
void SceneBuilder::weld_polygons(double tol) {
  Scene& s = scene_;
  size_t refs = 0;
  for (const RawPolygon& r : raw_) refs += r.vertices.size();
  Welder welder{tol, 2 * tol, s.vertices, {}, {}, {}, {}};
  welder.head.reserve(refs / 2);
  welder.exact.reserve(refs / 2);
  s.vertices.reserve(refs);
  // Vertices belong to one object, so (v0, v1) identifies an edge of that object.
  std::unordered_map<uint64_t, EdgeId> edge_map;
  edge_map.reserve(refs);
  for (Object& o : s.objects) o.polygons.clear();

  int collapsed = 0, merged = 0;
  std::string first_collapsed, first_merged;
  for (const RawPolygon& r : raw_) {
    std::vector<VertexId> ids;
    for (const Vec3& p : r.vertices) {
      const VertexId v = welder.insert(r.object, p);
      if (ids.empty() || ids.back() != v) ids.push_back(v);
    }
    while (ids.size() > 1 && ids.back() == ids.front()) ids.pop_back();
    if (ids.size() < 3) {
      if (collapsed++ == 0) first_collapsed = r.where;
      continue;
    }
    if (ids.size() < r.vertices.size() && merged++ == 0) first_merged = r.where;
    Polygon poly;
    poly.object = r.object;
    poly.vertices = ids;
    std::vector<Vec3> pts;
    for (VertexId v : ids) pts.push_back(s.vertices[v]);
    Vec3 n = newell(pts);
    poly.area = 0.5 * n.norm();
    if (!(poly.area > 0)) {
      warn(r.where + ": zero area after welding; dropped");
      continue;
    }
    poly.normal = n / n.norm();
    Vec3 centroid = Vec3::Zero();
    for (const Vec3& p : pts) centroid += p;
    poly.offset = poly.normal.dot(centroid / static_cast<double>(pts.size()));
    const PolygonId pid = static_cast<PolygonId>(s.polygons.size());
    for (size_t i = 0; i < ids.size(); ++i) {
      VertexId a = ids[i], c = ids[(i + 1) % ids.size()];
      if (a > c) std::swap(a, c);
      const uint64_t k = (static_cast<uint64_t>(a) << 32) | static_cast<uint32_t>(c);
      auto [it, fresh] = edge_map.try_emplace(k, static_cast<EdgeId>(s.edges.size()));
      if (fresh) {
        Edge e;
        e.v0 = a;
        e.v1 = c;
        e.object = r.object;
        s.edges.push_back(e);
      }
      std::vector<PolygonId>& users = s.edges[it->second].polygons;
      if (users.empty() || users.back() != pid) users.push_back(pid);
      poly.edges.push_back(it->second);
    }
    s.objects[r.object].polygons.push_back(pid);
    s.polygons.push_back(std::move(poly));
  }
  flush_polygon_warnings();
  if (collapsed > 0)
    warn(std::to_string(collapsed) + " polygon(s) collapse to fewer than 3 vertices when welded (tolerance " +
         fmt(tol) + ") and were dropped, first: " + first_collapsed);
  if (merged > 0)
    warn(std::to_string(merged) + " polygon(s) had neighbouring vertices welded together (tolerance " + fmt(tol) +
         "), first: " + first_merged);
}

// The aggregated warnings of add_polygon / add_polygon_lenient, one line per kind.
void SceneBuilder::flush_polygon_warnings() {
  if (zero_area_dropped_ > 0)
    warn(std::to_string(zero_area_dropped_) + " zero-area polygon(s) dropped, first: " + first_zero_area_);
  zero_area_dropped_ = 0;
  if (triangulated_ > 0)
    warn(std::to_string(triangulated_) + " non-planar polygon(s) split into triangles, first: " + first_triangulated_);
  triangulated_ = 0;
  if (repeated_ > 0)
    warn(std::to_string(repeated_) + " polygon(s) repeat a vertex consecutively (dropped), first: " + first_repeated_);
  repeated_ = 0;
}

// Stage 2: emitters that face no receiver — no polygon has a point in front of the emitter while
// facing it (or being two-sided) — are dropped.
void SceneBuilder::drop_emitters_facing_away(double tol) {
  Scene& s = scene_;
  std::vector<Emitter> facing;
  std::string first_away;
  int away = 0;
  for (Emitter& e : s.emitters) {
    bool faces = false;
    for (const Polygon& p : s.polygons) {
      bool in_front = false;
      for (VertexId v : p.vertices)
        if (e.normal.dot(s.vertices[v]) - e.offset > tol) {
          in_front = true;
          break;
        }
      if (!in_front) continue;
      bool sees = s.objects[p.object].two_sided;
      for (size_t i = 0; !sees && i < e.vertices.size(); ++i)
        if (p.normal.dot(e.vertices[i]) - p.offset > tol) sees = true;
      if (sees) {
        faces = true;
        break;
      }
    }
    if (faces)
      facing.push_back(std::move(e));
    else if (away++ == 0)
      first_away = e.name;
  }
  // A light that faces no receiver lights nothing: the back faces of a closed light box, or a
  // reversed winding. Skipped with one warning; a scene left without any light is an error.
  const std::string away_problem =
      "faces no receiver polygon (check its vertex order: it emits on its counter-clockwise side)";
  if (facing.empty()) fail("emitter '" + first_away + "'", away_problem + "; no emitter is left");
  if (away > 0) warn(std::to_string(away) + " emitter(s) skipped, first: emitter '" + first_away + "' " + away_problem);
  s.emitters = std::move(facing);
}

// Stage 3 (warnings only): emitters lying on a receiver polygon (coplanar and overlapping): the
// receiver would hide or z-fight with the light. Cheap: vertices and centroids strictly inside
// the other polygon, and properly crossing edges.
void SceneBuilder::warn_emitters_on_receivers(double diag, double tol) {
  const Scene& s = scene_;
  const double ptol = std::max(1e-6 * diag, 10 * tol);
  for (const Emitter& e : s.emitters) {
    std::vector<Vec2> ep = project(e.outer(), e.normal);
    Vec3 ec = Vec3::Zero();
    for (const Vec3& v : e.vertices) ec += v;
    ec /= static_cast<double>(e.vertices.size());
    for (size_t pi = 0; pi < s.polygons.size(); ++pi) {
      const Polygon& p = s.polygons[pi];
      if (std::abs(std::abs(p.normal.dot(e.normal)) - 1) > 1e-9) continue;
      if (std::abs(e.normal.dot(s.vertex(p, 0)) - e.offset) > ptol) continue;
      std::vector<Vec3> pts;
      for (VertexId v : p.vertices) pts.push_back(s.vertices[v]);
      const std::vector<Vec2> pp = project(pts, e.normal);
      bool overlap = strictly_inside(pp, project({ec}, e.normal)[0], ptol);
      for (const Vec2& q : ep) overlap = overlap || strictly_inside(pp, q, ptol);
      for (const Vec2& q : pp) overlap = overlap || strictly_inside(ep, q, ptol);
      for (size_t i = 0; i < ep.size() && !overlap; ++i)
        for (size_t j = 0; j < pp.size() && !overlap; ++j) {
          const Vec2 &a = ep[i], &b = ep[(i + 1) % ep.size()], &c = pp[j], &d = pp[(j + 1) % pp.size()];
          overlap = orient2d(a, b, c) * orient2d(a, b, d) < 0 && orient2d(c, d, a) * orient2d(c, d, b) < 0;
        }
      if (overlap) {
        warn("emitter '" + e.name + "' lies on polygon " + std::to_string(pi) + " of object '" +
             s.objects[p.object].name + "' (coplanar and overlapping); move the light slightly off the surface");
        break;
      }
    }
  }
}

// Stage 4 (warnings only): interpenetrating objects and objects buried in closed ones.
void SceneBuilder::warn_interpenetration(double diag, double tol) {
  const Scene& s = scene_;
  const auto pairs = interpenetrating_objects(s, std::max(1e-6 * diag, 10 * tol));
  const size_t shown = std::min<size_t>(pairs.size(), 5);
  for (size_t i = 0; i < shown; ++i)
    warn("objects '" + s.objects[pairs[i].first].name + "' and '" + s.objects[pairs[i].second].name +
         "' interpenetrate (an edge of one crosses a polygon of the other), which the paper's method "
         "does not allow; meshing inserts the lines where their polygons cross as contact edges");
  if (pairs.size() > shown)
    warn("... and " + std::to_string(pairs.size() - shown) + " more interpenetrating object pairs");
  const auto inside = objects_inside_solids(s, std::max(1e-6 * diag, 10 * tol));
  for (size_t i = 0; i < std::min<size_t>(inside.size(), 5); ++i)
    warn("object '" + s.objects[inside[i].first].name + "' is (partly) inside the closed object '" +
         s.objects[inside[i].second].name + "'; shadows there will be wrong");
  if (inside.size() > 5) warn("... and " + std::to_string(inside.size() - 5) + " more objects inside others");
}

Scene SceneBuilder::build() {
  if (raw_.empty()) fail("", "the scene has no polygons");
  if (scene_.emitters.empty()) fail("", "the scene has no emitters");

  Bounds3 b;
  for (const RawPolygon& r : raw_)
    for (const Vec3& p : r.vertices) b.extend(p);
  for (const Emitter& e : scene_.emitters)
    for (const Vec3& p : e.vertices) b.extend(p);
  const double diag = std::max(b.extent(), 1e-300);
  const double tol = kWeldRelTol * diag;

  weld_polygons(tol);
  if (scene_.polygons.empty()) fail("", "the scene has no usable polygons");
  for (const Object& o : scene_.objects)
    if (o.polygons.empty()) warn("object '" + o.name + "' has no polygons");
  drop_emitters_facing_away(tol);
  warn_emitters_on_receivers(diag, tol);
  if (check_interpenetration_) warn_interpenetration(diag, tol);

  if (scene_.cameras.empty()) scene_.cameras.push_back(default_camera(scene_));
  Scene out = std::move(scene_);
  scene_ = Scene();
  scene_.source = source_;
  raw_.clear();
  return out;
}

std::vector<std::pair<ObjectId, ObjectId>> interpenetrating_objects(const Scene& s, double tol) {
  std::vector<std::pair<ObjectId, ObjectId>> result;
  if (s.objects.size() < 2 || s.polygons.empty()) return result;
  Bounds3 sb;
  for (const Vec3& v : s.vertices) sb.extend(v);
  const Vec3 ext = sb.diagonal().cwiseMax(Vec3::Constant(1e-12 * std::max(sb.extent(), 1e-300)));
  const double volume = ext.x() * ext.y() * ext.z();
  const double n = static_cast<double>(s.polygons.size());
  double cell = std::cbrt(volume / n) * 1.5;
  cell = std::max(cell, ext.maxCoeff() / 200.0);
  std::array<int, 3> dims;
  for (int k = 0; k < 3; ++k) dims[k] = std::clamp(static_cast<int>(std::ceil(ext[k] / cell)), 1, 200);
  auto cell_of = [&](const Vec3& p, int k) {
    // Clamped before the conversion: on a flat axis (ext ~1e-12 of the size) a tolerance-padded
    // box maps far outside the int range (UB, found by fuzz_obj).
    return static_cast<int>(std::clamp(std::floor((p[k] - sb.lo[k]) / ext[k] * dims[k]), 0.0, double(dims[k] - 1)));
  };
  std::vector<std::vector<PolygonId>> grid(static_cast<size_t>(dims[0]) * dims[1] * dims[2]);
  auto index = [&](int x, int y, int z) { return (static_cast<size_t>(z) * dims[1] + y) * dims[0] + x; };
  std::vector<Bounds3> pb(s.polygons.size());
  for (size_t p = 0; p < s.polygons.size(); ++p) {
    for (VertexId v : s.polygons[p].vertices) pb[p].extend(s.vertices[v]);
    const Vec3 lo = pb[p].lo - Vec3::Constant(tol), hi = pb[p].hi + Vec3::Constant(tol);
    for (int z = cell_of(lo, 2); z <= cell_of(hi, 2); ++z)
      for (int y = cell_of(lo, 1); y <= cell_of(hi, 1); ++y)
        for (int x = cell_of(lo, 0); x <= cell_of(hi, 0); ++x)
          grid[index(x, y, z)].push_back(static_cast<PolygonId>(p));
  }
  std::vector<int> stamp(s.polygons.size(), -1);
  std::map<std::pair<ObjectId, ObjectId>, bool> found;
  std::vector<std::vector<Vec2>> proj(s.polygons.size());
  for (size_t ei = 0; ei < s.edges.size(); ++ei) {
    const Edge& e = s.edges[ei];
    const Vec3 a = s.vertices[e.v0], b = s.vertices[e.v1];
    Bounds3 eb;
    eb.extend(a);
    eb.extend(b);
    for (int z = cell_of(eb.lo, 2); z <= cell_of(eb.hi, 2); ++z)
      for (int y = cell_of(eb.lo, 1); y <= cell_of(eb.hi, 1); ++y)
        for (int x = cell_of(eb.lo, 0); x <= cell_of(eb.hi, 0); ++x)
          for (PolygonId p : grid[index(x, y, z)]) {
            if (stamp[p] == static_cast<int>(ei)) continue;
            stamp[p] = static_cast<int>(ei);
            const Polygon& poly = s.polygons[p];
            if (poly.object == e.object) continue;
            const auto key = std::minmax(e.object, poly.object);
            if (found.count(key)) continue;
            if ((eb.lo.array() > pb[p].hi.array() + tol).any() || (eb.hi.array() < pb[p].lo.array() - tol).any())
              continue;
            const double da = poly.normal.dot(a) - poly.offset, db = poly.normal.dot(b) - poly.offset;
            if (!((da > tol && db < -tol) || (da < -tol && db > tol))) continue;
            const Vec3 x3 = a + (b - a) * (da / (da - db));
            if (proj[p].empty()) {
              std::vector<Vec3> pts;
              for (VertexId v : poly.vertices) pts.push_back(s.vertices[v]);
              proj[p] = project(pts, poly.normal);
            }
            const Vec2 q = project({x3}, poly.normal)[0];
            if (strictly_inside(proj[p], q, tol)) found[key] = true;
          }
  }
  for (const auto& [k, v] : found) result.push_back(k);
  return result;
}

namespace {

bool near_boundary(const std::vector<Vec2>& poly, const Vec2& q, double tol) {
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Vec2 ab = poly[i] - poly[j];
    const double t = std::clamp((q - poly[j]).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
    if ((poly[j] + t * ab - q).norm() <= tol) return true;
  }
  return false;
}

// Point q relative to polygon p: 0 outside its plane band or its outline, 1 strictly inside the
// outline within the plane band (q is on the surface), -1 on the outline's boundary.
int on_polygon(const Scene& s, const Polygon& p, const Vec3& q, double tol) {
  if (std::abs(p.normal.dot(q) - p.offset) > tol) return 0;
  std::vector<Vec3> pts;
  for (VertexId v : p.vertices) pts.push_back(s.vertices[v]);
  const std::vector<Vec2> pp = project(pts, p.normal);
  const Vec2 x = project({q}, p.normal)[0];
  if (strictly_inside(pp, x, tol)) return 1;
  return near_boundary(pp, x, tol) ? -1 : 0;
}

// Parity of crossings of the ray q + t d (t > tol) with the polygons of an object; -1 when the
// ray grazes an edge (try another direction).
int crossings(const Scene& s, const Object& o, const Vec3& q, const Vec3& d, double tol) {
  int n = 0;
  for (PolygonId pid : o.polygons) {
    const Polygon& p = s.polygons[pid];
    const double den = p.normal.dot(d);
    if (std::abs(den) < 1e-12) continue;
    const double t = (p.offset - p.normal.dot(q)) / den;
    if (t <= tol) continue;
    std::vector<Vec3> pts;
    for (VertexId v : p.vertices) pts.push_back(s.vertices[v]);
    const std::vector<Vec2> pp = project(pts, p.normal);
    const Vec2 x = project({Vec3(q + t * d)}, p.normal)[0];
    if (near_boundary(pp, x, tol)) return -1;
    if (strictly_inside(pp, x, tol)) ++n;
  }
  return n;
}

}  // namespace

std::vector<std::pair<ObjectId, ObjectId>> objects_inside_solids(const Scene& s, double tol) {
  std::vector<std::pair<ObjectId, ObjectId>> result;
  const int no = static_cast<int>(s.objects.size());
  std::vector<Bounds3> ob(no);
  std::vector<char> solid(no, 0);
  for (int o = 0; o < no; ++o) {
    bool closed = !s.objects[o].polygons.empty();
    double volume = 0;
    for (PolygonId pid : s.objects[o].polygons) {
      const Polygon& p = s.polygons[pid];
      for (VertexId v : p.vertices) ob[o].extend(s.vertices[v]);
      for (EdgeId e : p.edges) closed = closed && s.edges[e].polygons.size() == 2;
      volume += p.offset * p.area / 3;
    }
    solid[o] = closed && volume > 0;  // outward-facing closed surface (a room faces inwards)
  }
  std::vector<int> order(no);
  for (int o = 0; o < no; ++o) order[o] = o;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return ob[a].lo.x() < ob[b].lo.x(); });
  const Vec3 dirs[3] = {Vec3(0.5773, 0.5771, 0.5779).normalized(), Vec3(-0.3134, 0.8102, 0.4951).normalized(),
                        Vec3(0.7071, -0.1093, -0.6987).normalized()};
  for (int b = 0; b < no; ++b) {
    if (!solid[b] || ob[b].empty()) continue;
    // Objects whose bounds lie within b's bounds (sorted by lo.x).
    auto first = std::lower_bound(order.begin(), order.end(), ob[b].lo.x() - tol,
                                  [&](int o, double x) { return ob[o].lo.x() < x; });
    for (auto it = first; it != order.end() && ob[*it].lo.x() <= ob[b].hi.x() + tol; ++it) {
      const int a = *it;
      if (a == b || ob[a].empty()) continue;
      if ((ob[a].lo.array() < ob[b].lo.array() - tol).any() || (ob[a].hi.array() > ob[b].hi.array() + tol).any())
        continue;
      // A vertex of a strictly inside b (not on b's surface) means their volumes overlap.
      const Object& oa = s.objects[a];
      int tested = 0;
      bool inside = false;
      for (size_t k = 0; k < oa.polygons.size() && tested < 4 && !inside; ++k) {
        const Vec3 q = s.vertex(s.polygons[oa.polygons[k]], 0);
        bool on_surface = false;
        for (PolygonId pid : s.objects[b].polygons)
          if (on_polygon(s, s.polygons[pid], q, tol) != 0) {
            on_surface = true;
            break;
          }
        if (on_surface) continue;
        ++tested;
        for (const Vec3& d : dirs) {
          const int n = crossings(s, s.objects[b], q, d, tol);
          if (n < 0) continue;
          inside = n % 2 == 1;
          break;
        }
      }
      if (inside) result.emplace_back(a, b);
    }
  }
  return result;
}

std::vector<MergedFace> merge_coplanar_faces(const std::vector<std::vector<Vec3>>& faces, double weld) {
  const int n = static_cast<int>(faces.size());
  std::vector<Vec3> pts;
  Welder welder{weld, 2 * weld, pts, {}, {}, {}, {}};
  std::vector<std::vector<VertexId>> ids(n);
  std::vector<Vec3> normal(n);
  for (int f = 0; f < n; ++f) {
    for (const Vec3& p : faces[f]) {
      const VertexId v = welder.insert(0, p);
      if (ids[f].empty() || ids[f].back() != v) ids[f].push_back(v);
    }
    while (ids[f].size() > 1 && ids[f].back() == ids[f].front()) ids[f].pop_back();
    const Vec3 nw = faces[f].size() >= 3 ? newell(faces[f]) : Vec3::Zero();
    normal[f] = nw.norm() > 0 ? Vec3(nw / nw.norm()) : Vec3::Zero();
  }
  auto key = [](VertexId a, VertexId b) { return (static_cast<uint64_t>(a) << 32) | static_cast<uint32_t>(b); };
  std::unordered_map<uint64_t, int> directed;  // edge a->b -> its face
  for (int f = 0; f < n; ++f)
    for (size_t i = 0; i < ids[f].size(); ++i) directed.emplace(key(ids[f][i], ids[f][(i + 1) % ids[f].size()]), f);
  // Union-find over faces sharing an edge in opposite directions with nearly equal normals (the
  // planarity of the union is checked on the merged loop).
  std::vector<int> parent(n);
  for (int f = 0; f < n; ++f) parent[f] = f;
  auto root = [&](int f) {
    while (parent[f] != f) f = parent[f] = parent[parent[f]];
    return f;
  };
  for (int f = 0; f < n; ++f)
    for (size_t i = 0; i < ids[f].size(); ++i) {
      auto it = directed.find(key(ids[f][(i + 1) % ids[f].size()], ids[f][i]));
      if (it == directed.end() || it->second == f || normal[f].dot(normal[it->second]) < 1 - 1e-6) continue;
      const int a = root(f), b = root(it->second);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  std::vector<MergedFace> out;
  std::vector<std::vector<int>> members(n);
  for (int f = 0; f < n; ++f) members[root(f)].push_back(f);
  for (int r = 0; r < n; ++r) {
    const std::vector<int>& comp = members[r];
    if (comp.empty()) continue;
    auto separate = [&] {
      for (int f : comp) out.push_back({faces[f], {f}, {}});
    };
    if (comp.size() == 1) {
      separate();
      continue;
    }
    // The boundary: directed edges whose reverse belongs to no face of the component; one
    // outgoing boundary edge per vertex, chained into a single loop.
    std::unordered_map<VertexId, VertexId> next;
    std::vector<char> in_comp(n, 0);
    for (int f : comp) in_comp[f] = 1;
    bool ok = true;
    double area = 0;
    for (int f : comp) {
      area += 0.5 * newell(faces[f]).norm();
      for (size_t i = 0; i < ids[f].size() && ok; ++i) {
        const VertexId a = ids[f][i], b = ids[f][(i + 1) % ids[f].size()];
        auto it = directed.find(key(b, a));
        if (it != directed.end() && in_comp[it->second]) continue;
        ok = next.emplace(a, b).second;  // two boundary edges leave a: a pinch
      }
    }
    // Chain the boundary edges into loops (each vertex has one outgoing boundary edge).
    std::vector<std::vector<VertexId>> loops;
    if (ok) {
      std::vector<VertexId> starts;
      for (const auto& [a, b] : next) starts.push_back(a);
      std::sort(starts.begin(), starts.end());  // deterministic loop order
      std::unordered_map<VertexId, char> used;
      for (VertexId s0 : starts) {
        if (used.count(s0)) continue;
        std::vector<VertexId> loop;
        for (VertexId v = s0; ok;) {
          loop.push_back(v);
          used[v] = 1;
          auto it = next.find(v);
          if (it == next.end() || loop.size() > next.size()) ok = false;
          if (!ok) break;
          v = it->second;
          if (v == s0) break;
          if (used.count(v)) ok = false;  // runs into another loop: not a closed chain
        }
        loops.push_back(std::move(loop));
      }
    }
    // One loop bounds the union; more bound an outer loop and holes (a connected union without
    // pinches): the outer one turns with the faces' normal, the holes against it.
    const Vec3 nf = normal[comp[0]];
    std::vector<std::vector<Vec3>> rings;
    int outer_index = -1;
    for (size_t l = 0; ok && l < loops.size(); ++l) {
      // Start at the smallest vertex id (deterministic), drop vertices between collinear edges.
      std::vector<VertexId>& loop = loops[l];
      std::rotate(loop.begin(), std::min_element(loop.begin(), loop.end()), loop.end());
      std::vector<Vec3> poly;
      for (size_t i = 0; i < loop.size(); ++i) {
        const Vec3 &a = pts[loop[(i + loop.size() - 1) % loop.size()]], &b = pts[loop[i]],
                   &c = pts[loop[(i + 1) % loop.size()]];
        const Vec3 u = b - a, w = c - b;
        if (u.cross(w).norm() <= 1e-12 * u.norm() * w.norm() && u.dot(w) > 0) continue;
        poly.push_back(b);
      }
      if (poly.size() < 3) {  // every vertex between collinear edges: nothing to merge into (fuzz_obj)
        ok = false;
        break;
      }
      if (newell(poly).dot(nf) > 0) {
        if (outer_index >= 0) ok = false;  // two outer loops
        outer_index = static_cast<int>(l);
      }
      rings.push_back(std::move(poly));
    }
    if (!ok || outer_index < 0) {
      separate();
      continue;
    }
    std::rotate(rings.begin(), rings.begin() + outer_index, rings.begin() + outer_index + 1);
    // Faces read from a file with few digits (6 in the usual OBJ exporters) are coplanar only to
    // their rounding, which for a merged disc can exceed the planarity tolerance: up to 10x that
    // tolerance, the loops' vertices are put on the outer loop's Newell plane (moving them by at
    // most that), so the light is planar to rounding, as the explicit backprojection and the
    // stored backprojections' evaluation both assume (they place points on the emitter's plane).
    {
      const Vec3 nw = newell(rings[0]).normalized();
      double lo = INFINITY, hi = -INFINITY, mean = 0;
      size_t count = 0;
      for (const auto& r : rings)
        for (const Vec3& p : r) {
          const double h = nw.dot(p);
          lo = std::min(lo, h), hi = std::max(hi, h), mean += h, ++count;
        }
      mean /= static_cast<double>(count);
      const double size = bounds_of(rings[0]).extent(), dev = 0.5 * (hi - lo);
      if (dev <= 10 * SceneBuilder::kPlanarRelTol * size)
        for (auto& r : rings)
          for (Vec3& p : r) p -= (nw.dot(p) - mean) * nw;
    }
    // The faces tile the region exactly when, as 1-chains, their boundaries sum to its loops and
    // each loop is simple, each hole inside the outer loop, with the same area.
    Checked c;
    bool tiled = check_polygon(rings[0], c).empty() && c.dropped == 0;
    double region = c.area;
    for (size_t h = 1; tiled && h < rings.size(); ++h) {
      Checked ch;
      tiled = check_polygon(rings[h], ch).empty() && ch.dropped == 0;
      region -= ch.area;
      // As add_emitter checks it: strictly inside, beyond 1e-9 of the light's size.
      const std::vector<Vec2> o2 = project(rings[0], nf);
      const double tol = 1e-9 * bounds_of(rings[0]).extent();
      for (const Vec2& q : project(rings[h], nf)) tiled = tiled && strictly_inside(o2, q, tol);
    }
    if (!tiled || std::abs(region - area) > 1e-9 * area) {
      separate();
      continue;
    }
    MergedFace mf{std::move(rings[0]), comp, {}};
    for (size_t h = 1; h < rings.size(); ++h) mf.holes.push_back(std::move(rings[h]));
    out.push_back(std::move(mf));
  }
  return out;
}

Camera default_camera(const Scene& s) {
  const Bounds3 b = s.bounds();
  Camera c;
  c.name = "default";
  // Up: opposite to the mean emitter normal, snapped to the dominant axis.
  Vec3 m = Vec3::Zero();
  for (const Emitter& e : s.emitters) m -= e.normal * e.area;
  int up = 2;
  if (m.norm() > 0) {
    m.cwiseAbs().maxCoeff(&up);
    if (m[up] < 0 && up != 2) up = 2;  // lights facing up: unclear, keep z
  }
  if (m.norm() > 0 && m[up] < 0) up = 2;
  c.up = Vec3::Zero();
  c.up[up] = 1;
  const int h0 = (up + 1) % 3, h1 = (up + 2) % 3;
  const Vec3 d = b.diagonal(), ctr = b.center();
  // Enclosed room: each of the 6 faces of the bounding box is mostly covered by polygons lying
  // in that face's plane.
  bool enclosed = true;
  const double tol = 1e-6 * b.extent();
  for (int axis = 0; axis < 3 && enclosed; ++axis)
    for (int side = 0; side < 2 && enclosed; ++side) {
      const double plane = side ? b.hi[axis] : b.lo[axis];
      double covered = 0;
      for (const Polygon& p : s.polygons) {
        if (std::abs(std::abs(p.normal[axis]) - 1) > 1e-9) continue;
        if (std::abs(s.vertex(p, 0)[axis] - plane) > tol) continue;
        covered += p.area;
      }
      const double face = d[(axis + 1) % 3] * d[(axis + 2) % 3];
      if (!(covered >= 0.5 * face)) enclosed = false;
    }
  const int along = d[h0] >= d[h1] ? h0 : h1;  // look along the longer horizontal axis
  if (enclosed) {
    c.eye = ctr;
    c.eye[along] = b.lo[along] + 0.04 * d[along];
    c.eye[up] = b.lo[up] + 0.6 * d[up];
    c.target = ctr;
    c.target[up] = b.lo[up] + 0.3 * d[up];
    c.fov_deg = 60;
  } else {
    c.fov_deg = 40;
    const double r = 0.5 * b.extent();
    const double dist = r / std::sin(0.5 * c.fov_deg * M_PI / 180.0) * 1.05;
    Vec3 dir = Vec3::Zero();
    dir[along] = -1;
    dir[up] = 0.5;
    dir.normalize();
    c.target = ctr;
    c.eye = ctr + dist * dir;
  }
  return c;
}

}  // namespace penumbra
