#include "interp/bake.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>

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

// An open-addressing table of ids (linear probing) for the bake's vertex and corner tables. An
// entry matches a key when its full hash and the key are equal, as in std::unordered_map with
// cached hash codes (so the same keys are merged as there), without a node allocation per
// lookup.
class FlatIndex {
 public:
  explicit FlatIndex(size_t expected = 0) { grow(expected); }
  void reserve(size_t expected) { grow(expected); }
  // The id of the key with hash h that equal(id) accepts; else `fresh`, stored (second: true).
  template <class Equal>
  std::pair<uint32_t, bool> find_or_insert(uint64_t h, Equal&& equal, uint32_t fresh) {
    if (2 * (size_ + 1) > slots_.size()) grow(size_ + 1);
    for (size_t i = spread(h) & mask_;; i = (i + 1) & mask_) {
      Slot& s = slots_[i];
      if (s.id == kEmpty) {
        s = {h, fresh};
        ++size_;
        return {fresh, true};
      }
      if (s.h == h && equal(s.id)) return {s.id, false};
    }
  }

 private:
  static constexpr uint32_t kEmpty = 0xffffffffu;
  struct Slot {
    uint64_t h = 0;
    uint32_t id = kEmpty;
  };
  // The keys' hashes can be weak in their low bits (coordinates with trailing zero bits): mixed
  // (splitmix64's finalizer) before taking a slot.
  static size_t spread(uint64_t h) {
    h ^= h >> 30, h *= 0xbf58476d1ce4e5b9ULL;
    h ^= h >> 27, h *= 0x94d049bb133111ebULL;
    return size_t(h ^ (h >> 31));
  }
  void grow(size_t n) {
    size_t cap = 16;
    while (cap < 2 * n) cap *= 2;
    if (cap <= slots_.size()) return;
    std::vector<Slot> old(cap);
    old.swap(slots_);
    mask_ = cap - 1;
    for (const Slot& s : old)
      if (s.id != kEmpty) {
        size_t i = spread(s.h) & mask_;
        while (slots_[i].id != kEmpty) i = (i + 1) & mask_;
        slots_[i] = s;
      }
  }
  std::vector<Slot> slots_;
  size_t size_ = 0, mask_ = 0;
};

// The triangles of one side of one polygon, with their own vertex table (merged per object).
struct SideMesh {
  std::vector<F3> positions, colours;
  std::vector<uint32_t> indices;
  FlatIndex index;  // equal position and colour: one vertex
  long domain_triangles = 0;
  uint32_t vertex(const Vec3& p, const RGB& c) {
    return vertex_f(F3{float(p.x()), float(p.y()), float(p.z())}, F3{float(c[0]), float(c[1]), float(c[2])});
  }
  uint32_t vertex_f(const F3& p, const F3& c) {
    const VertexKey key{p[0], p[1], p[2], c[0], c[1], c[2]};
    const auto [id, added] = index.find_or_insert(
        VertexKeyHash()(key), [&](uint32_t i) { return positions[i] == p && colours[i] == c; },
        uint32_t(positions.size()));
    if (added) positions.push_back(p), colours.push_back(c);
    return id;
  }
  // Appends `m`'s triangles: a vertex keeps the first index it had in this mesh or in `m` (the
  // numbering emitting m's triangles here one by one would give).
  void append(const SideMesh& m) {
    std::vector<uint32_t> to(m.positions.size());
    index.reserve(positions.size() + m.positions.size());
    for (size_t v = 0; v < m.positions.size(); ++v) to[v] = vertex_f(m.positions[v], m.colours[v]);
    for (uint32_t i : m.indices) indices.push_back(to[i]);
    domain_triangles += m.domain_triangles;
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
    // The domain triangles are subdivided independently, in parallel by fixed blocks whose
    // leaves are concatenated in order: the leaves of a serial subdivision.
    out.domain_triangles += long(base.size());
    const size_t blocks = (base.size() + kBaseBlock - 1) / kBaseBlock;
    std::vector<std::vector<Leaf>> leaves(blocks);
    tbb::parallel_for(size_t(0), blocks, [&](size_t k) {
      for (size_t i = k * kBaseBlock; i < std::min(base.size(), (k + 1) * kBaseBlock); ++i) {
        const auto& b = base[i];
        subdivide(leaves[k], int(i), fr, fn[i], b[0], b[1], b[2], value(fr, fn[i], b[0]), value(fr, fn[i], b[1]),
                  value(fr, fn[i], b[2]), 0);
      }
    });
    size_t n = 0;
    for (const auto& l : leaves) n += l.size();
    leaves_.reserve(n);
    for (auto& l : leaves) leaves_.insert(leaves_.end(), l.begin(), l.end()), std::vector<Leaf>().swap(l);
    close_t_junctions(out, fr, fn);
    return out;
  }

 private:
  // rho/pi times E at q: the first emitter from the element being baked, the others from their
  // own interpolants.
  // `inside`: a point of the triangle the value is for, when q lies on a domain edge of another
  // emitter's interpolants (a point inserted into an edge): those are looked up a millionth of
  // the way towards it, on the triangle's side of any discontinuity there.
  RGB value(const ReceiverFrame& fr, const std::function<double(const Vec2&)>& f0, const Vec2& q,
            const Vec2* inside = nullptr) const {
    const Vec3 P = fr.to_3d(inside ? q + 1e-6 * (*inside - q) : q);
    RGB e = scene_.emitters[recs_[0]->emitter].radiance * f0(q);
    for (size_t k = 1; k < recs_.size(); ++k) {
      const Emitter& em = scene_.emitters[recs_[k]->emitter];
      if (em.normal.dot(P) > em.offset) e += em.radiance * set_.of(*recs_[k]).factor(recs_[k]->mesh->frame().to_2d(P));
    }
    return rho_pi_ * e;
  }
  // A triangle of the subdivision, in the side's 2-D frame: corners, their values, the domain
  // element that gave them.
  struct Leaf {
    Vec2 p[3];
    RGB v[3];
    int element;
  };
  // Domain triangles subdivided, and leaves closed, by one task: a side's blocks are fixed, so
  // the result does not depend on the thread count.
  static constexpr size_t kBaseBlock = 16, kLeafBlock = 512;
  void subdivide(std::vector<Leaf>& leaves, int element, const ReceiverFrame& fr,
                 const std::function<double(const Vec2&)>& f, const Vec2& a, const Vec2& b, const Vec2& c,
                 const RGB& va, const RGB& vb, const RGB& vc, int depth) const {
    const Vec2 ab = 0.5 * (a + b), bc = 0.5 * (b + c), ca = 0.5 * (c + a), g = (a + b + c) / 3.0;
    const RGB vab = value(fr, f, ab), vbc = value(fr, f, bc), vca = value(fr, f, ca);
    double err = std::max({std::abs(luminance(vab - 0.5 * (va + vb))), std::abs(luminance(vbc - 0.5 * (vb + vc))),
                           std::abs(luminance(vca - 0.5 * (vc + va)))});
    if (err <= tol_) err = std::abs(luminance(value(fr, f, g) - (va + vb + vc) / 3.0));
    if (err <= tol_ || depth >= o_.max_depth) {
      leaves.push_back({{a, b, c}, {va, vb, vc}, element});
      return;
    }
    subdivide(leaves, element, fr, f, a, ab, ca, va, vab, vca, depth + 1);
    subdivide(leaves, element, fr, f, ab, b, bc, vab, vb, vbc, depth + 1);
    subdivide(leaves, element, fr, f, ca, bc, c, vca, vbc, vc, depth + 1);
    subdivide(leaves, element, fr, f, ab, bc, ca, vab, vbc, vca, depth + 1);
  }
  // Neighbouring domains (and neighbouring triangles of one domain) are subdivided to different
  // depths, and the constrained triangulation puts vertices on the rectangles' sides: a corner
  // of one triangle can lie inside an edge of its neighbour (a T-junction, which a rasterizer
  // shows as a crack). Every such corner is inserted into the edge it lies on, with the value of
  // the triangle's own element there; the triangle becomes a fan from its opposite corner (points
  // on one edge) or from its centroid (on more), so the side's triangles meet edge to edge.
  void close_t_junctions(SideMesh& out, const ReceiverFrame& fr,
                         const std::vector<std::function<double(const Vec2&)>>& fn) {
    struct Key {
      size_t operator()(const Vec2& q) const {
        uint64_t a, b;
        std::memcpy(&a, &q.x(), 8), std::memcpy(&b, &q.y(), 8);
        return size_t((a * 0x9e3779b97f4a7c15ULL) ^ (b + 0x7f4a7c159e3779b9ULL + (a << 6)));
      }
    };
    struct Eq {
      bool operator()(const Vec2& p, const Vec2& q) const { return p.x() == q.x() && p.y() == q.y(); }
    };
    // The distinct corners, numbered in order of first appearance, and each leaf's.
    const size_t nl = leaves_.size();
    std::vector<Vec2> corners;
    std::vector<std::array<int, 3>> ids(nl);
    Box2 box;
    {
      FlatIndex index(nl);
      for (size_t t = 0; t < nl; ++t)
        for (int k = 0; k < 3; ++k) {
          const Vec2& q = leaves_[t].p[k];
          const auto [id, added] = index.find_or_insert(
              Key()(q), [&](uint32_t i) { return Eq()(corners[i], q); }, uint32_t(corners.size()));
          if (added) corners.push_back(q), box.extend(q);
          ids[t][size_t(k)] = int(id);
        }
    }
    // Corners a rounding error apart (1e-12 of the side's size: the same point reached by two
    // computations) become one, the first in (x, y) order: else float positions tell them apart.
    const double merge = 1e-12 * box.diagonal();
    struct Sorted {
      double x, y;
      int i;
    };
    std::vector<Sorted> order(corners.size());
    std::vector<int> rep(corners.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = {corners[i].x(), corners[i].y(), int(i)}, rep[i] = int(i);
    // (Distinct corners differ in x or y, but for 0 and -0: any sort gives this order.)
    tbb::parallel_sort(order.begin(), order.end(),
                       [](const Sorted& p, const Sorted& q) { return p.x < q.x || (p.x == q.x && p.y < q.y); });
    for (size_t k = 0; k < order.size(); ++k) {
      const int i = order[k].i;
      if (rep[size_t(i)] != i) continue;
      for (size_t m = k + 1; m < order.size() && order[m].x - order[k].x <= merge; ++m)
        if (std::abs(order[m].y - order[k].y) <= merge) rep[size_t(order[m].i)] = i;
    }
    for (size_t t = 0; t < nl; ++t)
      for (int k = 0; k < 3; ++k) {
        ids[t][size_t(k)] = rep[size_t(ids[t][size_t(k)])];
        leaves_[t].p[k] = corners[size_t(ids[t][size_t(k)])];
      }
    // Edges used by one leaf only: the outline's, and both sides of every T-junction (the long
    // edge and the short ones along it, which chain from one end of it to the other). Leaf edges
    // grouped by their smaller end (counting sort), then compared by the other end.
    std::vector<uint8_t> single(3 * nl, 0);
    std::vector<uint8_t> is_candidate(corners.size(), 0);  // an end of a single edge
    {
      std::vector<uint32_t> begin(corners.size() + 1, 0);
      for (size_t t = 0; t < nl; ++t)
        for (int k = 0; k < 3; ++k) ++begin[size_t(std::min(ids[t][size_t(k)], ids[t][size_t(k + 1) % 3])) + 1];
      for (size_t i = 1; i < begin.size(); ++i) begin[i] += begin[i - 1];
      std::vector<std::pair<int, uint32_t>> by_end(3 * nl);  // (larger end, 3 leaf + edge)
      std::vector<uint32_t> fill(begin.begin(), begin.end() - 1);
      for (size_t t = 0; t < nl; ++t)
        for (int k = 0; k < 3; ++k) {
          const int a = ids[t][size_t(k)], b = ids[t][size_t(k + 1) % 3];
          by_end[fill[size_t(std::min(a, b))]++] = {std::max(a, b), uint32_t(3 * t + size_t(k))};
        }
      for (size_t c = 0; c < corners.size(); ++c)
        for (uint32_t i = begin[c]; i < begin[c + 1]; ++i) {
          bool alone = true;
          for (uint32_t j = begin[c]; j < begin[c + 1] && alone; ++j)
            alone = j == i || by_end[j].first != by_end[i].first;
          if (alone) single[by_end[i].second] = 1, is_candidate[c] = 1, is_candidate[size_t(by_end[i].first)] = 1;
        }
    }
    std::vector<int> candidates;  // end points of single edges, in increasing order
    for (size_t c = 0; c < corners.size(); ++c)
      if (is_candidate[c]) candidates.push_back(int(c));
    // A uniform grid of them, 64 cells per 2 of them (they cluster along the T-junction edges,
    // which are the ones scanned), CSR: cell_begin[c] .. cell_begin[c + 1].
    Box2 cbox;
    for (int c : candidates) cbox.extend(corners[size_t(c)]);
    const Vec2 cext = (cbox.hi - cbox.lo).cwiseMax(1e-300);
    const double want = std::sqrt(cext.x() * cext.y() / double(std::max<size_t>(1, candidates.size())) * 2.0) / 8;
    const int nx = std::clamp(int(cext.x() / std::max(want, cext.x() / 2048)) + 1, 1, 2048);
    const int ny = std::clamp(int(cext.y() / std::max(want, cext.y() / 2048)) + 1, 1, 2048);
    const auto gx = [&](double x) { return std::clamp(int((x - cbox.lo.x()) / cext.x() * nx), 0, nx - 1); };
    const auto gy = [&](double y) { return std::clamp(int((y - cbox.lo.y()) / cext.y() * ny), 0, ny - 1); };
    std::vector<int> cell_begin(size_t(nx) * ny + 1, 0), in_cell(candidates.size());
    for (int c : candidates) ++cell_begin[size_t(gy(corners[size_t(c)].y())) * nx + gx(corners[size_t(c)].x()) + 1];
    for (size_t i = 1; i < cell_begin.size(); ++i) cell_begin[i] += cell_begin[i - 1];
    {
      std::vector<int> fill(cell_begin.begin(), cell_begin.end() - 1);
      for (int c : candidates)
        in_cell[size_t(fill[size_t(gy(corners[size_t(c)].y())) * nx + gx(corners[size_t(c)].x())]++)] = c;
    }
    const double cell = std::min(cext.x() / nx, cext.y() / ny);
    const double eps = 1e-9;  // relative to the edge's length
    // Each fixed block of leaves is closed into a mesh of its own, in parallel; appended in
    // order they number the vertices as closing the leaves one by one would.
    const size_t blocks = (nl + kLeafBlock - 1) / kLeafBlock;
    std::vector<SideMesh> parts(blocks);
    tbb::parallel_for(size_t(0), blocks, [&](size_t bk) {
      SideMesh& part = parts[bk];
      part.index.reserve(2 * kLeafBlock);
      std::vector<std::pair<double, int>> on;  // (t, corner) inside one edge
      std::vector<Vec2> ring;
      std::vector<RGB> ring_v;
      for (size_t t = bk * kLeafBlock; t < std::min(nl, (bk + 1) * kLeafBlock); ++t) {
        const Leaf& l = leaves_[t];
        ring.clear(), ring_v.clear();
        const Vec2 g = (l.p[0] + l.p[1] + l.p[2]) / 3.0;
        int edges_hit = 0, hit_edge = -1;
        for (int e = 0; e < 3; ++e) {
          const Vec2 a = l.p[e], b = l.p[(e + 1) % 3], d = b - a;
          const double len2 = d.squaredNorm();
          on.clear();
          if (single[3 * t + size_t(e)]) {
            // Points along the edge at most a cell apart: every point of the edge lies in the
            // 3 x 3 cells around one of them (a long diagonal edge must not scan its bounding box).
            const int steps = int(std::min(1e7, std::sqrt(len2) / cell)) + 1;
            int px = -9, py = -9;
            for (int k = 0; k <= steps; ++k) {
              const Vec2 at = a + (double(k) / steps) * d;
              const int cx = gx(at.x()), cy = gy(at.y());
              if (cx == px && cy == py) continue;
              for (int y = std::max(0, cy - 1); y <= std::min(ny - 1, cy + 1); ++y)
                for (int x = std::max(0, cx - 1); x <= std::min(nx - 1, cx + 1); ++x) {
                  if (std::abs(x - px) <= 1 && std::abs(y - py) <= 1) continue;  // seen from the last point
                  for (int m = cell_begin[size_t(y) * nx + x]; m < cell_begin[size_t(y) * nx + x + 1]; ++m) {
                    const int c = in_cell[size_t(m)];
                    const Vec2 q = corners[size_t(c)] - a;
                    const double u = q.dot(d) / len2;
                    if (u > eps && u < 1 - eps && std::abs(q.x() * d.y() - q.y() * d.x()) <= eps * len2)
                      on.emplace_back(u, c);
                  }
                }
              px = cx, py = cy;
            }
            std::sort(on.begin(), on.end());
          }
          ring.push_back(a), ring_v.push_back(l.v[e]);
          for (const auto& [u, i] : on)
            ring.push_back(corners[size_t(i)]),
                ring_v.push_back(value(fr, fn[size_t(l.element)], corners[size_t(i)], &g));
          if (!on.empty()) ++edges_hit, hit_edge = e;
        }
        if (edges_hit == 0) {
          emit(part, fr.to_3d(l.p[0]), fr.to_3d(l.p[1]), fr.to_3d(l.p[2]), l.v[0], l.v[1], l.v[2]);
          continue;
        }
        const int m = int(ring.size());
        if (edges_hit == 1) {
          // Fan from the corner opposite the split edge: ring index of corner (hit_edge + 2) % 3.
          int apex = 0;
          for (int k = 0; k < m; ++k)
            if (Eq()(ring[size_t(k)], l.p[(hit_edge + 2) % 3])) apex = k;
          for (int k = 1; k + 1 < m; ++k) {
            const int i = (apex + k) % m, j = (apex + k + 1) % m;
            emit(part, fr.to_3d(ring[size_t(apex)]), fr.to_3d(ring[size_t(i)]), fr.to_3d(ring[size_t(j)]),
                 ring_v[size_t(apex)], ring_v[size_t(i)], ring_v[size_t(j)]);
          }
          continue;
        }
        const RGB vg = value(fr, fn[size_t(l.element)], g);
        for (int k = 0; k < m; ++k) {
          const int j = (k + 1) % m;
          emit(part, fr.to_3d(g), fr.to_3d(ring[size_t(k)]), fr.to_3d(ring[size_t(j)]), vg, ring_v[size_t(k)],
               ring_v[size_t(j)]);
        }
      }
    });
    for (SideMesh& part : parts) out.append(part), part = SideMesh();
    leaves_.clear();
  }
  void emit(SideMesh& out, const Vec3& a, const Vec3& b, const Vec3& c, const RGB& va, const RGB& vb,
            const RGB& vc) const {
    // A sliver whose float corners coincide has no area to show; dropped, the edges of its
    // neighbours still meet (its two long edges are one edge used twice).
    if (f3(a) == f3(b) || f3(b) == f3(c) || f3(c) == f3(a)) return;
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
  std::vector<Leaf> leaves_;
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
  // Both sides of every polygon, in parallel (each side into its own slot), then merged per
  // object in polygon order: the output does not depend on the thread count.
  std::vector<SideMesh> sides(2 * scene.polygons.size());
  tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(size_t(0), sides.size(), [&](size_t i) {
      const PolygonId p = PolygonId(i / 2);
      const Vec3 n = (i % 2 ? -1.0 : 1.0) * scene.polygons[p].normal;
      sides[i] = SideBaker(scene, set, o, p, n).run();
    });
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
    for (const auto& t : triangulate_polygon_with_holes(e.vertices, e.hole_begin, e.normal))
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
