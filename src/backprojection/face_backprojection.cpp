#include "backprojection/face_backprojection.h"

#include <algorithm>
#include <cmath>

#include "backprojection/eq1_terms.h"
#include "geometry/predicates.h"

namespace penumbra {

namespace {
// Two lines on the emitter plane are parallel (their crossing at infinity: position()'s `ok`
// false) when the sine of their angle is at most this: rounding of a plane through P and an edge
// parallel to a light edge leaves ~1e-17, a real crossing within the light needs far more
// (docs/ARCHITECTURE.md, robustness tolerances).
constexpr double kParallelSine = 1e-9;
}  // namespace

// ---- FaceBackprojection -------------------------------------------------------------------

void FaceBackprojection::add_loop(const std::vector<BpElement>& loop) {
  elements.insert(elements.end(), loop.begin(), loop.end());
  loop_end.push_back(int(elements.size()));
}

namespace {

// The first smallest rotation of loop [b, e) (loops are short: the quadratic scan is fine).
size_t smallest_rotation(const BpElement* l, size_t n) {
  size_t best = 0;
  for (size_t s = 1; s < n; ++s)
    for (size_t i = 0; i < n; ++i) {
      const BpElement& x = l[(s + i) % n];
      const BpElement& y = l[(best + i) % n];
      if (x < y) {
        best = s;
        break;
      }
      if (y < x) break;
    }
  return best;
}

}  // namespace

void FaceBackprojection::canonicalize() {
  // Already canonical (lists from the incremental update and the explicit path mostly are, and
  // the store interns every face's): nothing to move, no copies.
  bool canonical = true;
  for (int k = 0; k < loops() && canonical; ++k) {
    const BpElement* l = elements.data() + loop_begin(k);
    canonical = smallest_rotation(l, size_t(loop_end[k] - loop_begin(k))) == 0 &&
                (k == 0 ||
                 !std::lexicographical_compare(l, l + (loop_end[k] - loop_begin(k)),
                                               elements.data() + loop_begin(k - 1), elements.data() + loop_end[k - 1]));
  }
  if (canonical) return;
  std::vector<std::vector<BpElement>> ls;
  for (int k = 0; k < loops(); ++k) {
    std::vector<BpElement> l(elements.begin() + loop_begin(k), elements.begin() + loop_end[k]);
    std::rotate(l.begin(), l.begin() + long(smallest_rotation(l.data(), l.size())), l.end());
    ls.push_back(std::move(l));
  }
  std::sort(ls.begin(), ls.end());
  elements.clear();
  loop_end.clear();
  for (const auto& l : ls) add_loop(l);
}

std::string FaceBackprojection::text() const {
  if (empty()) return "empty";
  std::string s;
  for (int k = 0; k < loops(); ++k) {
    if (k) s += ' ';
    s += '(';
    for (int i = loop_begin(k); i < loop_end[k]; ++i) {
      if (i > loop_begin(k)) s += ' ';
      s += to_string(elements[i]);
    }
    s += ')';
  }
  return s;
}

FaceBackprojection lists_of(const BackprojectionInstance& inst) {
  FaceBackprojection bp;
  bp.emitter = inst.emitter;
  std::vector<BpElement> l;
  auto add = [&](const BpLoop& loop) {
    l.clear();
    for (const BpVertex& v : loop.vertices) l.push_back(v.element);
    bp.add_loop(l);
  };
  for (const BpPolygon& p : inst.polygons) {
    add(p.outer);
    for (const BpLoop& h : p.holes) add(h);
  }
  bp.canonicalize();
  return bp;
}

FaceBackprojection full_lists(EmitterId id, const Emitter& e) {
  FaceBackprojection bp;
  bp.emitter = id;
  std::vector<BpElement> l;
  for (int k = 0; k < e.loops(); ++k) {  // the outer loop, then the holes (clockwise)
    l.clear();
    for (int i = e.loop_begin(k); i < e.loop_end(k); ++i) l.push_back(BpElement::emitter_vertex(i));
    bp.add_loop(l);
  }
  if (e.loops() > 1) bp.canonicalize();  // loop order as the stored lists have it
  return bp;
}

FaceBackprojection empty_lists(EmitterId id) {
  FaceBackprojection bp;
  bp.emitter = id;
  return bp;
}

// ---- BackprojectionStore ------------------------------------------------------------------

int BackprojectionStore::intern(FaceBackprojection bp) {
  bp.canonicalize();
  std::vector<int> key;
  key.reserve(3 * bp.elements.size() + bp.loop_end.size() + 1);
  key.push_back(bp.emitter);
  for (int k = 0; k < bp.loops(); ++k) {
    for (int i = bp.loop_begin(k); i < bp.loop_end[k]; ++i) {
      key.push_back(int(bp.elements[i].type));
      key.push_back(bp.elements[i].a);
      key.push_back(bp.elements[i].b);
    }
    key.push_back(-1000000);  // loop separator (no element field takes this value)
  }
  auto [it, fresh] = index_.emplace(std::move(key), int(table_.size()));
  if (fresh) table_.push_back(std::move(bp));
  return it->second;
}

long BackprojectionStore::stored_elements() const {
  long n = 0;
  for (const auto& b : table_) n += long(b.elements.size());
  return n;
}

// ---- BackprojectionEvaluator --------------------------------------------------------------

BackprojectionEvaluator::BackprojectionEvaluator(const Scene& scene) : scene_(scene) {}

bool BackprojectionEvaluator::line_plane(int line, const Vec3& P, Vec3& n, double& d) const {
  if (line >= 0) {
    const Edge& e = scene_.edges[line];
    const Vec3 a = scene_.vertices[e.v0] - P, b = scene_.vertices[e.v1] - P;
    n = a.cross(b);
    d = n.dot(P);
    return n.squaredNorm() > 0;
  }
  if (is_plane_trace(line)) {
    const Polygon& p = scene_.polygons[plane_trace_polygon(line)];
    n = p.normal;
    d = p.offset;
    return true;
  }
  return false;
}

Vec3 BackprojectionEvaluator::position(EmitterId k, const BpElement& el, const Vec3& P, bool* ok) const {
  const Emitter& em = scene_.emitters[k];
  if (ok) *ok = true;
  switch (el.type) {
    case BpElement::Type::EmitterVertex:
      return em.vertices[el.a];
    case BpElement::Type::EmitterEdgeSceneEdge: {
      // Plane (P, scene edge) ∩ the emitter edge's line: x = v0 + t (v1 - v0), n.x = d.
      Vec3 n;
      double d;
      const Vec3& v0 = em.vertices[el.a];
      const Vec3 dv = em.vertices[size_t(em.next(el.a))] - v0;
      const bool good = line_plane(el.b, P, n, d);
      const double den = n.dot(dv);
      if (!good || den == 0) {
        if (ok) *ok = false;
        return v0;
      }
      // The two lines on the emitter plane (dv, and n x normal) parallel where the sine of their
      // angle, |n.dv| / (|n x normal| |dv|), is below rounding: their crossing is at infinity,
      // not ~1e16 light sizes away (docs/ARCHITECTURE.md, robustness tolerances). Likewise no
      // line where the plane is parallel to the emitter's.
      const double s = n.cross(em.normal).norm();
      if (ok && !(std::abs(den) > kParallelSine * s * dv.norm() && s > kParallelSine * n.norm())) *ok = false;
      return v0 + ((d - n.dot(v0)) / den) * dv;
    }
    case BpElement::Type::SceneEdgeSceneEdge: {
      // Two edges with a common vertex v: their planes through P meet in the line P v, so the
      // element is v's projection through P — also where the two planes coincide (P in the
      // plane of both: a receiver's own edges on its horizon), which Cramer's rule cannot solve.
      if (el.a >= 0 && el.b >= 0) {
        const Edge &ea = scene_.edges[el.a], &eb = scene_.edges[el.b];
        const VertexId v = ea.v0 == eb.v0 || ea.v0 == eb.v1 ? ea.v0 : (ea.v1 == eb.v0 || ea.v1 == eb.v1 ? ea.v1 : -1);
        if (v >= 0) {
          const Vec3 r = scene_.vertices[v] - P;
          const double den = em.normal.dot(r);
          if (den == 0) {
            if (ok) *ok = false;
            return em.vertices[0];
          }
          return P + ((em.offset - em.normal.dot(P)) / den) * r;
        }
      }
      // Otherwise the two planes through P and each scene edge meet in a line through P; its
      // crossing with the emitter plane: three planes, Cramer's rule.
      Vec3 n1, n2;
      double d1, d2;
      const bool good = line_plane(el.a, P, n1, d1) && line_plane(el.b, P, n2, d2);
      const Vec3& n3 = em.normal;
      const double d3 = em.offset;
      const Vec3 c23 = n2.cross(n3), c31 = n3.cross(n1), c12 = n1.cross(n2);
      const double det = n1.dot(c23);
      if (!good || det == 0) {
        if (ok) *ok = false;
        return em.vertices[0];
      }
      // Parallel on the emitter plane (directions n1 x n3, n2 x n3; unit n3): the sine of their
      // angle is |det| / (|n3 x n1| |n2 x n3|).
      if (ok && !(std::abs(det) > kParallelSine * c31.norm() * c23.norm())) *ok = false;
      return (d1 * c23 + d2 * c31 + d3 * c12) / det;
    }
  }
  return em.vertices[0];
}

void BackprojectionEvaluator::positions(const FaceBackprojection& bp, const Vec3& P, BpScratch& s) const {
  s.pos.resize(bp.elements.size());
  for (size_t i = 0; i < bp.elements.size(); ++i) s.pos[i] = position(bp.emitter, bp.elements[i], P);
}

double BackprojectionEvaluator::loop_area(EmitterId k, const FaceBackprojection& bp, int loop,
                                          const BpScratch& s) const {
  const int b = bp.loop_begin(loop), e = bp.loop_end[loop];
  Vec3 nv = Vec3::Zero();
  for (int i = b; i < e; ++i) nv += s.pos[i].cross(s.pos[i + 1 < e ? i + 1 : b]);
  return 0.5 * nv.dot(scene_.emitters[k].normal);
}

double BackprojectionEvaluator::factor(const FaceBackprojection& bp, const Vec3& P, const Vec3& n, BpScratch& s) const {
  // Eq. 1 with horizon clipping over the element positions at P (eq1_terms.h: the same
  // evaluation as at several points of one face at once).
  double F = 0.0;
  eq1_factors(*this, bp, &P, &n, 1, &F, s);
  return F;
}

RGB BackprojectionEvaluator::irradiance(const FaceBackprojection& bp, const Vec3& P, const Vec3& n,
                                        BpScratch& s) const {
  if (bp.empty()) return RGB::Zero();
  return scene_.emitters[bp.emitter].radiance * factor(bp, P, n, s);
}

BackprojectionInstance BackprojectionEvaluator::instance(const FaceBackprojection& bp, const Vec3& P) const {
  BackprojectionInstance inst;
  inst.emitter = bp.emitter;
  if (bp.empty()) return inst;
  const Emitter& em = scene_.emitters[bp.emitter];
  BpScratch s;
  positions(bp, P, s);
  const Vec3 u = (em.vertices[1] - em.vertices[0]).normalized(), v = em.normal.cross(u);
  auto loop_of = [&](int k) {
    BpLoop l;
    for (int i = bp.loop_begin(k); i < bp.loop_end[k]; ++i) l.vertices.push_back({s.pos[i], bp.elements[i]});
    return l;
  };
  std::vector<Vec2> loop2;
  auto inside = [&](int k, const Vec3& q) {  // in the emitter plane's (u, v)
    loop2.clear();
    for (int i = bp.loop_begin(k); i < bp.loop_end[k]; ++i) loop2.emplace_back(s.pos[i].dot(u), s.pos[i].dot(v));
    return point_in_polygon(loop2, Vec2(q.dot(u), q.dot(v))) == PolygonSide::Inside;
  };
  std::vector<int> outer;
  std::vector<double> area(bp.loops());
  for (int k = 0; k < bp.loops(); ++k) {
    area[k] = loop_area(bp.emitter, bp, k, s);
    if (area[k] >= 0) outer.push_back(k);
  }
  std::vector<int> slot(bp.loops(), -1);
  for (int k : outer) {
    slot[k] = int(inst.polygons.size());
    inst.polygons.push_back({loop_of(k), {}});
  }
  for (int k = 0; k < bp.loops(); ++k) {
    if (area[k] >= 0) continue;
    // The hole's centroid of its first edge midpoint, nudged inside the hole, lies in its outer.
    const int b = bp.loop_begin(k);
    const Vec3 q = 0.5 * (s.pos[b] + s.pos[b + 1 < bp.loop_end[k] ? b + 1 : b]);
    int best = -1;
    for (int o : outer)
      if (inside(o, q) && (best < 0 || area[o] < area[best])) best = o;
    if (best < 0 && !outer.empty()) best = outer[0];
    if (best < 0) {  // a hole with no outer loop: keep it visible as its own (bad) polygon
      inst.polygons.push_back({loop_of(k), {}});
      continue;
    }
    inst.polygons[slot[best]].holes.push_back(loop_of(k));
  }
  canonicalize(inst);
  return inst;
}

}  // namespace penumbra
