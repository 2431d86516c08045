#include "geometry/polygon.h"

#include <cmath>
#include <utility>

#include "geometry/predicates.h"

namespace penumbra {

Vec3 newell_vector(const std::vector<Vec3>& poly) {
  Vec3 s = Vec3::Zero();
  const size_t n = poly.size();
  if (n < 3) return s;
  // Relative to the first vertex, so the sum does not lose digits far from the origin.
  const Vec3& o = poly[0];
  for (size_t k = 1; k + 1 < n; ++k) s += (poly[k] - o).cross(poly[k + 1] - o);
  return s;
}

std::vector<Vec3> clip_polygon_to_halfspace(const std::vector<Vec3>& poly, const Vec3& n, double offset) {
  std::vector<Vec3> out;
  const size_t m = poly.size();
  if (m == 0) return out;
  out.reserve(m + 2);
  for (size_t k = 0; k < m; ++k) {
    const Vec3& a = poly[k];
    const Vec3& b = poly[(k + 1) % m];
    const double da = n.dot(a) - offset, db = n.dot(b) - offset;
    if (da >= 0) out.push_back(a);
    if ((da > 0 && db < 0) || (da < 0 && db > 0)) {
      const double t = da / (da - db);  // in (0, 1): no division by zero
      Vec3 x = a + t * (b - a);
      out.push_back(x);
    }
  }
  return out;
}

DropAxisFrame::DropAxisFrame(const Vec3& n) {
  const Vec3 a = n.cwiseAbs();
  drop = (a.x() >= a.y() && a.x() >= a.z()) ? 0 : (a.y() >= a.z() ? 1 : 2);
  i = (drop + 1) % 3;
  j = (drop + 2) % 3;
  // (e_i, e_j, e_drop) is right-handed, so CCW in (i, j) is CCW about +e_drop.
  if (n[drop] < 0) std::swap(i, j);
}

namespace {

// Ear clipping of `ring` (indices into q, a weakly simple loop: a vertex may appear twice, at
// the two ends of a bridge to a hole).
std::vector<std::array<int, 3>> clip_ears(const std::vector<Vec2>& q, std::vector<int> ring) {
  std::vector<std::array<int, 3>> tris;
  const int n = static_cast<int>(ring.size());
  if (n < 3) return tris;
  double area2 = 0;
  for (int k = 0; k < n; ++k) {
    const Vec2 &a = q[ring[k]], &b = q[ring[(k + 1) % n]];
    area2 += a.x() * b.y() - b.x() * a.y();
  }
  const double sign = area2 >= 0 ? 1.0 : -1.0;  // orientation of the polygon in the frame
  auto orient = [&](int a, int b, int c) { return sign * orient2d(q[a], q[b], q[c]); };  // exact sign
  auto emit = [&](int a, int b, int c) {
    if (sign > 0)
      tris.push_back({a, b, c});
    else
      tris.push_back({a, c, b});  // keep triangles CCW about `normal` as the input was
  };
  while (ring.size() > 3) {
    const int m = static_cast<int>(ring.size());
    bool clipped = false;
    for (int k = 0; k < m && !clipped; ++k) {
      const int ip = ring[(k + m - 1) % m], ic = ring[k], in = ring[(k + 1) % m];
      const double o = orient(ip, ic, in);
      if (o < 0) continue;  // reflex
      if (o == 0) {         // collinear (or spike): removing it does not change the region
        ring.erase(ring.begin() + k);
        clipped = true;
        break;
      }
      bool empty = true;
      for (int r = 0; r < m && empty; ++r) {
        const int iv = ring[r];
        if (iv == ip || iv == ic || iv == in) continue;
        if (q[iv] == q[ip] || q[iv] == q[ic] || q[iv] == q[in]) continue;
        if (orient(ip, ic, iv) >= 0 && orient(ic, in, iv) >= 0 && orient(in, ip, iv) >= 0) empty = false;
      }
      if (!empty) continue;
      emit(ip, ic, in);
      ring.erase(ring.begin() + k);
      clipped = true;
    }
    if (!clipped) {  // not simple (or numerically so): fan out what is left
      for (size_t k = 1; k + 1 < ring.size(); ++k)
        if (orient(ring[0], ring[k], ring[k + 1]) != 0) emit(ring[0], ring[k], ring[k + 1]);
      return tris;
    }
  }
  if (orient(ring[0], ring[1], ring[2]) != 0) emit(ring[0], ring[1], ring[2]);
  return tris;
}

// Do segments ab and cd cross at a point interior to both (exact signs)?
bool properly_cross(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  return orient2d(a, b, c) * orient2d(a, b, d) < 0 && orient2d(c, d, a) * orient2d(c, d, b) < 0;
}

}  // namespace

std::vector<std::array<int, 3>> triangulate_polygon(const std::vector<Vec3>& poly, const Vec3& normal) {
  const DropAxisFrame frame(normal);
  std::vector<Vec2> q(poly.size());
  std::vector<int> ring(poly.size());
  for (size_t k = 0; k < poly.size(); ++k) q[k] = frame.to2(poly[k]), ring[k] = static_cast<int>(k);
  return clip_ears(q, std::move(ring));
}

std::vector<std::array<int, 3>> triangulate_polygon_with_holes(const std::vector<Vec3>& pts,
                                                               const std::vector<int>& hole_begin, const Vec3& normal) {
  if (hole_begin.empty()) return triangulate_polygon(pts, normal);
  const DropAxisFrame frame(normal);
  const int n = static_cast<int>(pts.size());
  std::vector<Vec2> q(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) q[size_t(k)] = frame.to2(pts[size_t(k)]);
  std::vector<std::pair<int, int>> loops;  // [begin, end) of each loop
  for (size_t l = 0; l <= hole_begin.size(); ++l)
    loops.emplace_back(l == 0 ? 0 : hole_begin[l - 1], l < hole_begin.size() ? hole_begin[l] : n);
  std::vector<std::pair<int, int>> edges;  // every boundary edge, for the bridges' visibility
  for (const auto& [b, e] : loops)
    for (int k = b; k < e; ++k) edges.emplace_back(k, k + 1 < e ? k + 1 : b);
  auto inside_loop = [&](size_t l, const Vec2& x) {
    std::vector<Vec2> lp(q.begin() + loops[l].first, q.begin() + loops[l].second);
    return point_in_polygon(lp, x) == PolygonSide::Inside;
  };
  // The outer loop as the ring; each hole joins it by a bridge from one of its vertices to a
  // ring vertex that sees it (the shortest such segment: it crosses no boundary edge and its
  // midpoint lies in the region), traversed both ways.
  std::vector<int> ring;
  for (int k = loops[0].first; k < loops[0].second; ++k) ring.push_back(k);
  for (size_t h = 1; h < loops.size(); ++h) {
    double best = INFINITY;
    int best_hv = -1, best_r = -1;
    for (int hv = loops[h].first; hv < loops[h].second; ++hv)
      for (int r = 0; r < static_cast<int>(ring.size()); ++r) {
        const Vec2 &a = q[size_t(hv)], &b = q[size_t(ring[size_t(r)])];
        const double d = (b - a).squaredNorm();
        if (!(d < best) || d == 0) continue;
        bool clear = true;
        for (const auto& [e0, e1] : edges)
          if (properly_cross(a, b, q[size_t(e0)], q[size_t(e1)])) clear = false;
        for (int v = 0; v < n && clear; ++v)  // no vertex inside the segment
          if (q[size_t(v)] != a && q[size_t(v)] != b && orient2d(a, b, q[size_t(v)]) == 0 &&
              (q[size_t(v)] - a).dot(b - a) > 0 && (q[size_t(v)] - b).dot(a - b) > 0)
            clear = false;
        const Vec2 mid = 0.5 * (a + b);
        clear = clear && inside_loop(0, mid);
        for (size_t o = 1; o < loops.size() && clear; ++o) clear = !inside_loop(o, mid);
        if (clear) best = d, best_hv = hv, best_r = r;
      }
    if (best_hv < 0) continue;  // not a proper hole (outside or crossing): left out
    // ring[best_r] -> hole from best_hv around -> best_hv -> ring[best_r] -> rest of the ring.
    std::vector<int> joined(ring.begin(), ring.begin() + best_r + 1);
    const int b = loops[h].first, len = loops[h].second - b;
    for (int k = 0; k <= len; ++k) joined.push_back(b + (best_hv - b + k) % len);
    joined.insert(joined.end(), ring.begin() + best_r, ring.end());
    ring = std::move(joined);
    // The bridge is now a boundary edge (both ways) for later holes' visibility.
    edges.emplace_back(best_hv, ring[size_t(best_r)]);
  }
  return clip_ears(q, std::move(ring));
}

}  // namespace penumbra
