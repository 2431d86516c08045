#include "geometry/polygon.h"

#include <cmath>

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

std::vector<std::array<int, 3>> triangulate_polygon(const std::vector<Vec3>& poly, const Vec3& normal) {
  std::vector<std::array<int, 3>> tris;
  const int n = static_cast<int>(poly.size());
  if (n < 3) return tris;
  DropAxisFrame frame(normal);
  std::vector<Vec2> q(n);
  for (int k = 0; k < n; ++k) q[k] = frame.to2(poly[k]);
  double area2 = 0;
  for (int k = 0; k < n; ++k) area2 += q[k].x() * q[(k + 1) % n].y() - q[(k + 1) % n].x() * q[k].y();
  const double sign = area2 >= 0 ? 1.0 : -1.0;  // orientation of the polygon in the frame
  auto orient = [&](int a, int b, int c) { return sign * orient2d(q[a], q[b], q[c]); };  // exact sign

  std::vector<int> ring(n);
  for (int k = 0; k < n; ++k) ring[k] = k;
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

}  // namespace penumbra
