#include "interp/bake.h"

#include <tbb/parallel_for.h>

#include <chrono>
#include <cstring>
#include <functional>
#include <unordered_map>

#include "geometry/polygon.h"

namespace penumbra {
namespace {

using F3 = std::array<float, 3>;
F3 f3(const Vec3& v) { return {float(v.x()), float(v.y()), float(v.z())}; }
double luminance(const RGB& c) { return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]; }

using VertexKey = std::array<float, 6>;  // position, colour
struct VertexKeyHash {
  size_t operator()(const VertexKey& k) const {
    uint64_t h = 1469598103934665603ull;  // FNV-1a over the floats' bits
    for (float f : k) {
      uint32_t b;
      std::memcpy(&b, &f, 4);
      h = (h ^ b) * 1099511628211ull;
    }
    return size_t(h);
  }
};

// The triangles of one side of one polygon, with their own vertex table (merged per object).
struct SideMesh {
  std::vector<F3> positions, colours;
  std::vector<uint32_t> indices;
  std::unordered_map<VertexKey, uint32_t, VertexKeyHash> index;  // equal position and colour: one vertex
  long domain_triangles = 0;
  uint32_t vertex(const Vec3& p, const RGB& c) {
    const VertexKey key{float(p.x()), float(p.y()), float(p.z()), float(c[0]), float(c[1]), float(c[2])};
    const auto [it, added] = index.emplace(key, uint32_t(positions.size()));
    if (added) positions.push_back({key[0], key[1], key[2]}), colours.push_back({key[3], key[4], key[5]});
    return it->second;
  }
};

class SideBaker {
 public:
  SideBaker(const Scene& scene, const InterpolantSet& set, const BakeOptions& o, PolygonId poly, const Vec3& n)
      : scene_(scene), set_(set), o_(o), poly_(poly), n_(n) {
    for (EmitterId k = 0; k < EmitterId(scene.emitters.size()); ++k) {
      const ReceiverRecord* r = set.mesh().find(poly, k);
      if (r && r->normal.dot(n) > 0) recs_.push_back(r);
    }
    rho_pi_ = scene.objects[scene.polygons[poly].object].reflectance / M_PI;
  }

  SideMesh run() {
    SideMesh out;
    const Polygon& pg = scene_.polygons[poly_];
    std::vector<Vec3> pts;
    for (size_t i = 0; i < pg.vertices.size(); ++i) pts.push_back(scene_.vertex(pg, int(i)));
    if (recs_.empty()) {  // receives nothing on this side: black, as `render` shows it
      for (const auto& t : triangulate_polygon(pts, pg.normal)) {
        ++out.domain_triangles;
        emit(out, pts[t[0]], pts[t[1]], pts[t[2]], RGB::Zero(), RGB::Zero(), RGB::Zero());
      }
      return out;
    }
    const ReceiverRecord& r0 = *recs_.front();
    const ReceiverInterpolant& in0 = set_.of(r0);
    double peak = 0;
    for (const ReceiverRecord* r : recs_) peak += luminance(scene_.emitters[r->emitter].radiance) * set_.of(*r).peak();
    tol_ = o_.max_error * peak * luminance(rho_pi_);
    const ReceiverFrame& fr = r0.mesh->frame();
    std::vector<std::array<Vec2, 3>> base;
    std::vector<std::function<double(const Vec2&)>> fn;
    for (const TensorInterpolant& t : in0.tensor()) {
      const Rect2& d = t.domain();
      const Vec2 c[4] = {d.lo, {d.hi.x(), d.lo.y()}, d.hi, {d.lo.x(), d.hi.y()}};
      base.push_back({c[0], c[1], c[2]}), fn.push_back([&t](const Vec2& q) { return t(q); });
      base.push_back({c[0], c[2], c[3]}), fn.push_back([&t](const Vec2& q) { return t(q); });
    }
    for (const auto& tri : in0.triangles()) {
      base.push_back({tri.q.corner(0), tri.q.corner(1), tri.q.corner(2)});
      fn.push_back([&tri](const Vec2& q) { return tri.q(q); });
    }
    if (base.empty()) {  // no domains (the record's peak is 0): the polygon as it is
      for (const auto& t : triangulate_polygon(pts, pg.normal)) {
        base.push_back({fr.to_2d(pts[t[0]]), fr.to_2d(pts[t[1]]), fr.to_2d(pts[t[2]])});
        fn.push_back([&in0](const Vec2& q) { return in0.factor(q); });
      }
    }
    for (size_t i = 0; i < base.size(); ++i) {
      ++out.domain_triangles;
      const auto& b = base[i];
      subdivide(out, fr, fn[i], b[0], b[1], b[2], value(fr, fn[i], b[0]), value(fr, fn[i], b[1]), value(fr, fn[i], b[2]), 0);
    }
    return out;
  }

 private:
  // rho/pi times E at q: the first emitter from the element being baked, the others from their
  // own interpolants.
  RGB value(const ReceiverFrame& fr, const std::function<double(const Vec2&)>& f0, const Vec2& q) const {
    const Vec3 P = fr.to_3d(q);
    RGB e = scene_.emitters[recs_[0]->emitter].radiance * f0(q);
    for (size_t k = 1; k < recs_.size(); ++k) {
      const Emitter& em = scene_.emitters[recs_[k]->emitter];
      if (em.normal.dot(P) > em.offset) e += em.radiance * set_.of(*recs_[k]).factor(recs_[k]->mesh->frame().to_2d(P));
    }
    return rho_pi_ * e;
  }
  void subdivide(SideMesh& out, const ReceiverFrame& fr, const std::function<double(const Vec2&)>& f, const Vec2& a,
                 const Vec2& b, const Vec2& c, const RGB& va, const RGB& vb, const RGB& vc, int depth) {
    const Vec2 ab = 0.5 * (a + b), bc = 0.5 * (b + c), ca = 0.5 * (c + a), g = (a + b + c) / 3.0;
    const RGB vab = value(fr, f, ab), vbc = value(fr, f, bc), vca = value(fr, f, ca);
    double err = std::max({std::abs(luminance(vab - 0.5 * (va + vb))), std::abs(luminance(vbc - 0.5 * (vb + vc))),
                           std::abs(luminance(vca - 0.5 * (vc + va)))});
    if (err <= tol_) err = std::abs(luminance(value(fr, f, g) - (va + vb + vc) / 3.0));
    if (err <= tol_ || depth >= o_.max_depth) {
      emit(out, fr.to_3d(a), fr.to_3d(b), fr.to_3d(c), va, vb, vc);
      return;
    }
    subdivide(out, fr, f, a, ab, ca, va, vab, vca, depth + 1);
    subdivide(out, fr, f, ab, b, bc, vab, vb, vbc, depth + 1);
    subdivide(out, fr, f, ca, bc, c, vca, vbc, vc, depth + 1);
    subdivide(out, fr, f, ab, bc, ca, vab, vbc, vca, depth + 1);
  }
  void emit(SideMesh& out, const Vec3& a, const Vec3& b, const Vec3& c, const RGB& va, const RGB& vb, const RGB& vc) const {
    const bool flip = (b - a).cross(c - a).dot(n_) < 0;  // counter-clockwise about the side's normal
    out.indices.push_back(out.vertex(a, va));
    out.indices.push_back(flip ? out.vertex(c, vc) : out.vertex(b, vb));
    out.indices.push_back(flip ? out.vertex(b, vb) : out.vertex(c, vc));
  }

  const Scene& scene_;
  const InterpolantSet& set_;
  const BakeOptions& o_;
  PolygonId poly_;
  Vec3 n_;
  std::vector<const ReceiverRecord*> recs_;
  RGB rho_pi_;
  double tol_ = 0;
};

}  // namespace

long BakedScene::triangles() const {
  long n = 0;
  for (const BakedMesh& m : meshes) n += long(m.triangles());
  for (const BakedEmitter& e : emitters) n += long(e.positions.size() / 3);
  return n;
}

BakedScene bake(const Scene& scene, const InterpolantSet& set, const BakeOptions& o, BakeStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  // Both sides of every polygon, in parallel, then merged per object in polygon order.
  std::vector<SideMesh> sides(2 * scene.polygons.size());
  tbb::parallel_for(size_t(0), sides.size(), [&](size_t i) {
    const PolygonId p = PolygonId(i / 2);
    const Vec3 n = (i % 2 ? -1.0 : 1.0) * scene.polygons[p].normal;
    sides[i] = SideBaker(scene, set, o, p, n).run();
  });
  BakedScene out;
  BakeStats st;
  double scale = 0;
  for (const Object& obj : scene.objects) {
    if (obj.polygons.empty()) continue;
    BakedMesh m;
    m.name = obj.name;
    for (PolygonId p : obj.polygons)
      for (int s = 0; s < 2; ++s) {
        const SideMesh& sm = sides[2 * size_t(p) + s];
        const uint32_t base = uint32_t(m.positions.size());
        const Vec3 n = (s ? -1.0 : 1.0) * scene.polygons[p].normal;
        for (size_t v = 0; v < sm.positions.size(); ++v) {
          m.positions.push_back(sm.positions[v]);
          m.normals.push_back(f3(n));
          m.colours.push_back(sm.colours[v]);
          for (float c : sm.colours[v]) scale = std::max(scale, double(c));
        }
        for (uint32_t i : sm.indices) m.indices.push_back(base + i);
        for (size_t t = 0; t < sm.indices.size() / 3; ++t) m.polygon.push_back(p), m.side.push_back(s ? -1 : 1);
        st.domain_triangles += sm.domain_triangles;
        bool lit = false;
        for (EmitterId k = 0; k < EmitterId(scene.emitters.size()) && !lit; ++k) {
          const ReceiverRecord* r = set.mesh().find(p, k);
          lit = r && r->normal.dot(n) > 0;
        }
        if (lit) st.lit_triangles += long(sm.indices.size() / 3);
      }
    st.vertices += long(m.positions.size());
    out.meshes.push_back(std::move(m));
  }
  for (const Emitter& e : scene.emitters) {
    BakedEmitter be;
    be.name = e.name;
    be.normal = e.normal;
    be.radiance = e.radiance;
    for (const auto& t : triangulate_polygon(e.vertices, e.normal))
      for (int k = 0; k < 3; ++k) be.positions.push_back(f3(e.vertices[t[k]]));
    out.emitters.push_back(std::move(be));
  }
  out.cameras = scene.cameras;
  out.up = scene.cameras.front().up.normalized();
  out.extent = scene.bounds().extent();
  out.radiance_scale = scale > 0 ? scale : 1.0;
  st.triangles = out.triangles();
  st.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (stats) *stats = st;
  return out;
}

RGB baked_value(const BakedMesh& m, size_t t, const Vec3& p) {
  Vec3 v[3];
  RGB c[3];
  for (int k = 0; k < 3; ++k) {
    const uint32_t i = m.indices[3 * t + k];
    v[k] = Vec3(m.positions[i][0], m.positions[i][1], m.positions[i][2]);
    c[k] = RGB(m.colours[i][0], m.colours[i][1], m.colours[i][2]);
  }
  const Vec3 n = (v[1] - v[0]).cross(v[2] - v[0]);
  const double a = n.squaredNorm();
  if (!(a > 0)) return c[0];
  const double l1 = (p - v[0]).cross(v[2] - v[0]).dot(n) / a;
  const double l2 = (v[1] - v[0]).cross(p - v[0]).dot(n) / a;
  return (1 - l1 - l2) * c[0] + l1 * c[1] + l2 * c[2];
}

}  // namespace penumbra
