// Parts of the built-in scenes: subdivided hexahedra, prisms, rooms, desks and chairs. All
// furniture is built so that parts touch (coplanar contact faces, D0 contacts) without
// interpenetrating, and each part is its own object (so touching parts never weld).
#include "scene/builtin_parts.h"

#include <algorithm>
#include <cmath>

namespace penumbra::builtin {
namespace {

// Faces of a hexahedron as corner indices, CCW seen from outside (as SceneBuilder::add_hexahedron).
constexpr int kFaces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};

Vec3 trilinear(const Vec3 (&c)[8], const Vec3& t) {
  Vec3 p = Vec3::Zero();
  for (int i = 0; i < 8; ++i) {
    const double w = (i & 1 ? t.x() : 1 - t.x()) * (i & 2 ? t.y() : 1 - t.y()) * (i & 4 ? t.z() : 1 - t.z());
    p += w * c[i];
  }
  // Exact corners where the parameter is 0 or 1 on all axes (no rounding drift at vertices).
  for (int i = 0; i < 8; ++i)
    if (t == Vec3(i & 1 ? 1 : 0, i & 2 ? 1 : 0, i & 4 ? 1 : 0)) return c[i];
  return p;
}

Vec3 corner_param(int i) { return Vec3(i & 1 ? 1 : 0, i & 2 ? 1 : 0, i & 4 ? 1 : 0); }

}  // namespace

void Parts::hex(ObjectId o, const Vec3 (&local)[8], int mx, int my, int mz) const {
  Vec3 c[8];
  for (int i = 0; i < 8; ++i) c[i] = at(local[i]);
  const int counts[3] = {std::max(1, sub * mx), std::max(1, sub * my), std::max(1, sub * mz)};
  if (counts[0] == 1 && counts[1] == 1 && counts[2] == 1) {
    b.add_hexahedron(o, c, "");
    return;
  }
  for (const auto& f : kFaces) {
    const Vec3 p0 = corner_param(f[0]), p1 = corner_param(f[1]), p3 = corner_param(f[3]);
    const Vec3 ds = p1 - p0, dt = p3 - p0;  // face parameter directions
    int ns = 1, nt = 1;
    for (int k = 0; k < 3; ++k) {
      if (ds[k] != 0) ns = counts[k];
      if (dt[k] != 0) nt = counts[k];
    }
    auto q = [&](int i, int j) {
      // Parameters as k/n exactly, so shared edges of neighbouring faces get identical points.
      Vec3 t = p0;
      for (int k = 0; k < 3; ++k) {
        if (ds[k] != 0) t[k] = ds[k] > 0 ? double(i) / ns : double(ns - i) / ns;
        if (dt[k] != 0) t[k] = dt[k] > 0 ? double(j) / nt : double(nt - j) / nt;
      }
      return trilinear(c, t);
    };
    for (int i = 0; i < ns; ++i)
      for (int j = 0; j < nt; ++j) b.add_polygon(o, {q(i, j), q(i + 1, j), q(i + 1, j + 1), q(i, j + 1)}, "");
  }
}

void Parts::box(ObjectId o, const Vec3& lo, const Vec3& hi) const {
  Vec3 c[8];
  for (int i = 0; i < 8; ++i) c[i] = Vec3(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  hex(o, c);
}

void Parts::sheared(ObjectId o, double x0, double x1, double y0, double y1, double z0, double z1, double dx, double dy,
                    double taper, int mx, int my, int mz) const {
  Vec3 c[8];
  for (int i = 0; i < 8; ++i) {
    const bool top = i & 4;
    const double t = top ? taper : 0;
    c[i] = Vec3((i & 1 ? x1 - t : x0 + t) + (top ? dx : 0), (i & 2 ? y1 - t : y0 + t) + (top ? dy : 0), top ? z1 : z0);
  }
  hex(o, c, mx, my, mz);
}

void Parts::extrude(ObjectId o, std::vector<Vec3> poly, const Vec3& d) const {
  Vec3 n = Vec3::Zero();
  for (size_t i = 0; i < poly.size(); ++i) n += (poly[i] - poly[0]).cross(poly[(i + 1) % poly.size()] - poly[0]);
  if (n.dot(d) < 0) std::reverse(poly.begin(), poly.end());
  const size_t k = poly.size();
  std::vector<Vec3> bottom, top;
  for (size_t i = 0; i < k; ++i) {
    bottom.push_back(at(poly[k - 1 - i]));
    top.push_back(at(poly[i] + d));
  }
  b.add_polygon(o, bottom, "");
  b.add_polygon(o, top, "");
  for (size_t i = 0; i < k; ++i) {
    const Vec3 a = poly[i], c = poly[(i + 1) % k];
    b.add_polygon(o, {at(a), at(c), at(c + d), at(a + d)}, "");
  }
}

ObjectId add_room(SceneBuilder& b, const std::string& name, const RGB& refl, const Vec3& lo, const Vec3& hi, int fx,
                  int fy, int cx, int cy) {
  const ObjectId o = b.add_object(name, refl, false);
  auto grid = [](double a, double c, int n, int i) { return i == n ? c : a + (c - a) * i / n; };
  for (int j = 0; j < fy; ++j)
    for (int i = 0; i < fx; ++i) {
      const double x0 = grid(lo.x(), hi.x(), fx, i), x1 = grid(lo.x(), hi.x(), fx, i + 1);
      const double y0 = grid(lo.y(), hi.y(), fy, j), y1 = grid(lo.y(), hi.y(), fy, j + 1);
      b.add_polygon(o, {{x0, y0, lo.z()}, {x1, y0, lo.z()}, {x1, y1, lo.z()}, {x0, y1, lo.z()}}, "");
    }
  for (int j = 0; j < cy; ++j)
    for (int i = 0; i < cx; ++i) {
      const double x0 = grid(lo.x(), hi.x(), cx, i), x1 = grid(lo.x(), hi.x(), cx, i + 1);
      const double y0 = grid(lo.y(), hi.y(), cy, j), y1 = grid(lo.y(), hi.y(), cy, j + 1);
      b.add_polygon(o, {{x0, y0, hi.z()}, {x0, y1, hi.z()}, {x1, y1, hi.z()}, {x1, y0, hi.z()}}, "");
    }
  // Walls, facing inwards; bottom edges carry the floor grid, top edges the ceiling grid.
  std::vector<Vec3> w;
  // y = lo (normal +y): bottom x descending, top x ascending.
  w.clear();
  for (int i = fx; i >= 0; --i) w.emplace_back(grid(lo.x(), hi.x(), fx, i), lo.y(), lo.z());
  for (int i = 0; i <= cx; ++i) w.emplace_back(grid(lo.x(), hi.x(), cx, i), lo.y(), hi.z());
  b.add_polygon(o, w, "");
  // y = hi (normal -y): bottom x ascending, top x descending.
  w.clear();
  for (int i = 0; i <= fx; ++i) w.emplace_back(grid(lo.x(), hi.x(), fx, i), hi.y(), lo.z());
  for (int i = cx; i >= 0; --i) w.emplace_back(grid(lo.x(), hi.x(), cx, i), hi.y(), hi.z());
  b.add_polygon(o, w, "");
  // x = lo (normal +x): bottom y ascending, top y descending.
  w.clear();
  for (int j = 0; j <= fy; ++j) w.emplace_back(lo.x(), grid(lo.y(), hi.y(), fy, j), lo.z());
  for (int j = cy; j >= 0; --j) w.emplace_back(lo.x(), grid(lo.y(), hi.y(), cy, j), hi.z());
  b.add_polygon(o, w, "");
  // x = hi (normal -x): bottom y descending, top y ascending.
  w.clear();
  for (int j = fy; j >= 0; --j) w.emplace_back(hi.x(), grid(lo.y(), hi.y(), fy, j), lo.z());
  for (int j = 0; j <= cy; ++j) w.emplace_back(hi.x(), grid(lo.y(), hi.y(), cy, j), hi.z());
  b.add_polygon(o, w, "");
  return o;
}

void add_ceiling_light(SceneBuilder& b, const std::string& name, double x0, double x1, double y0, double y1, double z,
                       const RGB& radiance) {
  // Clockwise seen from above: the normal points down.
  b.add_emitter(name, {{x0, y0, z}, {x0, y1, z}, {x1, y1, z}, {x1, y0, z}}, radiance, "");
}

void add_desk(const Parts& p, int drawers, bool with_books) {
  const RGB wood(0.55, 0.40, 0.25), metal(0.6, 0.6, 0.62), dark(0.08, 0.08, 0.09), beige(0.75, 0.72, 0.65);
  p.box_object("desk-top", wood, {0, 0, 0.71}, {1.4, 0.7, 0.74});
  const double ped[2] = {0.02, 0.98};
  const char* side[2] = {"left", "right"};
  for (int s = 0; s < 2; ++s) {
    const double x0 = ped[s], x1 = ped[s] + 0.40;
    p.box_object(std::string("pedestal-") + side[s], wood, {x0, 0.02, 0}, {x1, 0.68, 0.71});
    const double h = (0.64 - 0.02 * (drawers - 1)) / drawers;
    for (int d = 0; d < drawers; ++d) {
      const double z0 = 0.04 + d * (h + 0.02), z1 = z0 + h, zm = 0.5 * (z0 + z1);
      const std::string tag = std::string(side[s]) + "-" + std::to_string(d);
      p.box_object("drawer-" + tag, wood * 0.9, {x0 + 0.02, 0, z0}, {x1 - 0.02, 0.02, z1});
      const double xm = 0.5 * (x0 + x1);
      p.box_object("handle-" + tag, metal, {xm - 0.05, -0.02, zm - 0.01}, {xm + 0.05, 0, zm + 0.01});
    }
  }
  p.box_object("modesty-panel", wood, {0.42, 0.62, 0.2}, {0.98, 0.66, 0.71});
  // Monitor: base, slanted neck, screen tilted back.
  p.box_object("monitor-base", dark, {0.6, 0.45, 0.74}, {0.8, 0.6, 0.76});
  p.sheared(p.object("monitor-neck", dark), 0.68, 0.72, 0.47, 0.49, 0.76, 0.95, 0, 0.035);
  p.sheared(p.object("monitor-screen", dark), 0.45, 0.95, 0.50, 0.53, 0.95, 1.25, 0, 0.05);
  // Keyboard: a wedge, higher at the back.
  p.extrude(p.object("keyboard", beige), {{0.5, 0.1, 0.74}, {0.5, 0.28, 0.74}, {0.5, 0.28, 0.765}, {0.5, 0.1, 0.75}},
            {0.45, 0, 0});
  // Lamp: base, slanted arm, tapered head.
  p.box_object("lamp-base", metal, {1.15, 0.45, 0.74}, {1.3, 0.6, 0.76});
  p.sheared(p.object("lamp-arm", metal), 1.21, 1.24, 0.51, 0.54, 0.76, 1.1, -0.12, -0.15);
  p.sheared(p.object("lamp-head", metal), 1.06, 1.16, 0.33, 0.42, 1.1, 1.16, 0, 0, 0.02);
  if (with_books) {
    const RGB cover[4] = {{0.6, 0.1, 0.1}, {0.1, 0.2, 0.6}, {0.1, 0.45, 0.15}, {0.7, 0.6, 0.1}};
    const double xs[4] = {0.05, 0.08, 0.11, 0.135}, hs[3] = {0.22, 0.20, 0.24};
    for (int i = 0; i < 3; ++i)
      p.box_object("book-" + std::to_string(i), cover[i], {xs[i], 0.45, 0.74}, {xs[i + 1], 0.66, 0.74 + hs[i]});
    p.sheared(p.object("book-3", cover[3]), 0.14, 0.17, 0.45, 0.66, 0.74, 0.94, 0.06, 0);
  }
}

void add_chair(const Parts& p, bool with_arms) {
  const RGB fabric(0.2, 0.25, 0.45), black(0.05, 0.05, 0.05), grey(0.4, 0.4, 0.42);
  const double R = 0.06, a = R * std::cos(M_PI / 5), L = 0.27, wd = 0.02;
  // Hub: pentagonal prism whose faces the five legs touch.
  std::vector<Vec3> pent;
  for (int k = 0; k < 5; ++k) {
    const double t = M_PI / 2 + 2 * M_PI * k / 5 - M_PI / 5;
    pent.emplace_back(R * std::cos(t), R * std::sin(t), 0.06);
  }
  p.extrude(p.object("chair-hub", black), pent, {0, 0, 0.07});
  for (int k = 0; k < 5; ++k) {
    const double t = M_PI / 2 + 2 * M_PI * k / 5;
    const Vec3 u(std::cos(t), std::sin(t), 0), w(-std::sin(t), std::cos(t), 0);
    // Leg: flat bottom at 0.06, top sloping from 0.12 (hub) down to 0.09 (tip).
    Vec3 c[8];
    for (int i = 0; i < 8; ++i) {
      const double uu = i & 1 ? a + L : a, ww = i & 2 ? wd : -wd;
      const double z = i & 4 ? (i & 1 ? 0.09 : 0.12) : 0.06;
      c[i] = uu * u + ww * w + Vec3(0, 0, z);
    }
    p.hex(p.object("chair-leg-" + std::to_string(k), black), c);
    // Caster under the tip.
    Vec3 d[8];
    for (int i = 0; i < 8; ++i) {
      const double uu = i & 1 ? a + L - 0.005 : a + L - 0.045, ww = i & 2 ? 0.015 : -0.015;
      d[i] = uu * u + ww * w + Vec3(0, 0, i & 4 ? 0.06 : 0.0);
    }
    p.hex(p.object("chair-caster-" + std::to_string(k), black), d);
  }
  std::vector<Vec3> oct;
  for (int k = 0; k < 8; ++k) oct.emplace_back(0.025 * std::cos(M_PI * k / 4), 0.025 * std::sin(M_PI * k / 4), 0.13);
  p.extrude(p.object("chair-column", grey), oct, {0, 0, 0.29});
  p.sheared(p.object("chair-seat", fabric), -0.23, 0.23, -0.22, 0.24, 0.42, 0.48, 0, 0, 0.02, 2, 2, 1);
  p.sheared(p.object("chair-back-bar", grey), -0.03, 0.03, -0.19, -0.16, 0.48, 0.58, 0, -0.06);
  p.sheared(p.object("chair-back", fabric), -0.2, 0.2, -0.27, -0.20, 0.58, 1.0, 0, -0.08, 0, 2, 1, 2);
  if (with_arms)
    for (int s = -1; s <= 1; s += 2) {
      const double x0 = s > 0 ? 0.17 : -0.20, x1 = x0 + 0.03;
      const std::string tag = s > 0 ? "right" : "left";
      p.sheared(p.object("chair-arm-post-" + tag, grey), x0, x1, -0.05, -0.01, 0.48, 0.68, 0, 0.04);
      p.box_object("chair-arm-pad-" + tag, black, {x0 - 0.015, -0.12, 0.68}, {x1 + 0.015, 0.2, 0.71});
    }
}

}  // namespace penumbra::builtin
