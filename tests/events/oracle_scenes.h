// Scenes and geometry helpers for the brute-force oracles of the event stages (D0 contacts,
// emitter EV enumeration, wedge casting): random non-interpenetrating scenes of closed boxes,
// L-shaped prisms (reflex corners), stacked boxes, floating plates and boxes hanging over a
// non-convex floor's notch, under a tilted light; the builtin and ../shared scenes; and
// polygon queries written directly on the scene's coordinates with the exact predicates
// (geometry/predicates.h), not through the code under test.
#pragma once
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "geometry/polygon.h"
#include "geometry/predicates.h"
#include "io/scene_loader.h"
#include "scene/builder.h"
#include "scene/builtin.h"
#include "test_paths.h"

namespace penumbra::testing {

inline std::vector<Vec3> polygon_points(const Scene& s, PolygonId p) {
  std::vector<Vec3> out;
  for (VertexId v : s.polygons[p].vertices) out.push_back(s.vertices[v]);
  return out;
}

// Where x (taken as lying on polygon p's plane) is relative to p: the exact crossing-number
// test in p's drop-axis frame (an exact map of the coordinates).
inline PolygonSide side_of_polygon(const Scene& s, PolygonId p, const Vec3& x) {
  const DropAxisFrame fr(s.polygons[p].normal);
  std::vector<Vec2> q;
  for (VertexId v : s.polygons[p].vertices) q.push_back(fr.to2(s.vertices[v]));
  return point_in_polygon(q, fr.to2(x));
}

inline double distance_to_segment(const Vec3& x, const Vec3& a, const Vec3& b) {
  const Vec3 d = b - a;
  const double l2 = d.squaredNorm();
  const double t = l2 > 0 ? std::clamp((x - a).dot(d) / l2, 0.0, 1.0) : 0.0;
  return (x - (a + t * d)).norm();
}

// Distance from x to the outline of polygon p.
inline double distance_to_outline(const Scene& s, PolygonId p, const Vec3& x) {
  const std::vector<Vec3> q = polygon_points(s, p);
  double d = INFINITY;
  for (size_t i = 0; i < q.size(); ++i) d = std::min(d, distance_to_segment(x, q[i], q[(i + 1) % q.size()]));
  return d;
}

// A prism over `base` (counter-clockwise seen from +z, may be non-convex) from z0 to z1, faces outward.
inline void add_l_prism(SceneBuilder& b, ObjectId o, const std::vector<Vec2>& base, double z0, double z1) {
  std::vector<Vec3> top, bottom;
  for (const Vec2& p : base) top.push_back({p.x(), p.y(), z1});
  for (auto it = base.rbegin(); it != base.rend(); ++it) bottom.push_back({it->x(), it->y(), z0});
  b.add_polygon(o, top, "top");
  b.add_polygon(o, bottom, "bottom");
  for (size_t i = 0; i < base.size(); ++i) {
    const Vec2 &p = base[i], &q = base[(i + 1) % base.size()];
    b.add_polygon(o, {{p.x(), p.y(), z0}, {q.x(), q.y(), z0}, {q.x(), q.y(), z1}, {p.x(), p.y(), z1}}, "side");
  }
}

// A random scene on an L-shaped floor ([-4, 4]^2 without the quadrant x, y > 1): one object per
// cell of a 3 x 3 grid of 2 x 2 cells (so objects never interpenetrate) — a box on the floor, a
// box floating, a box with a smaller box stacked on it, an L-shaped prism (reflex corners), a
// tilted open plate, or a box standing half over the floor's notch — and a quad light tilted up
// to 30 degrees, facing down, above everything.
inline Scene random_blocks_scene(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  SceneBuilder b("test:random-blocks-" + std::to_string(seed));
  const ObjectId floor = b.add_object("floor", RGB::Constant(0.8), false);
  b.add_polygon(floor, {{-4, -4, 0}, {4, -4, 0}, {4, 1, 0}, {1, 1, 0}, {1, 4, 0}, {-4, 4, 0}}, "floor");
  int k = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double cx = -2 + 2 * i, cy = -2 + 2 * j;
      const double hx = 0.25 + 0.45 * u(rng), hy = 0.25 + 0.45 * u(rng);
      const double ox = (0.7 - hx) * (2 * u(rng) - 1), oy = (0.7 - hy) * (2 * u(rng) - 1);
      const double x0 = cx + ox - hx, x1 = cx + ox + hx, y0 = cy + oy - hy, y1 = cy + oy + hy;
      const double h = 0.3 + 0.9 * u(rng);
      const ObjectId o = b.add_object("obj" + std::to_string(k++), RGB::Constant(0.5), false);
      if (i == 2 && j == 2) {  // the notch's cell: a box standing on the floor's corner (1, 1)
        b.add_box(o, Vec3(0.8, 0.8, 0), Vec3(1.6, 1.5, h), "box");
        continue;
      }
      switch (rng() % 5) {
        case 0:  // on the floor
          b.add_box(o, Vec3(x0, y0, 0), Vec3(x1, y1, h), "box");
          break;
        case 1: {  // floating
          const double z0 = 0.2 + 0.8 * u(rng);
          b.add_box(o, Vec3(x0, y0, z0), Vec3(x1, y1, z0 + h), "box");
          break;
        }
        case 2: {  // a smaller box on top of another one (face-to-face contact)
          b.add_box(o, Vec3(x0, y0, 0), Vec3(x1, y1, h), "box");
          const ObjectId o2 = b.add_object("obj" + std::to_string(k++), RGB::Constant(0.5), false);
          const double s = 0.3 + 0.4 * u(rng);
          b.add_box(o2, Vec3(x0 + s * (x1 - x0) * 0.5, y0 + 0.1 * (y1 - y0), h),
                    Vec3(x1 - s * (x1 - x0) * 0.5, y1 - 0.1 * (y1 - y0), h + 0.4), "box");
          break;
        }
        case 3:  // an L-shaped prism on the floor
          add_l_prism(b, o,
                      {{x0, y0},
                       {x1, y0},
                       {x1, 0.5 * (y0 + y1)},
                       {0.5 * (x0 + x1), 0.5 * (y0 + y1)},
                       {0.5 * (x0 + x1), y1},
                       {x0, y1}},
                      0, h);
          break;
        default: {  // a tilted plate (an open surface: every edge a boundary edge)
          const double z = 0.5 + u(rng), tx = 0.4 * (u(rng) - 0.5), ty = 0.4 * (u(rng) - 0.5);
          auto at = [&](double x, double y) { return Vec3(x, y, z + tx * (x - cx) + ty * (y - cy)); };
          b.add_polygon(o, {at(x0, y0), at(x1, y0), at(x1, y1), at(x0, y1)}, "plate");
        }
      }
    }
  const double a = (30 * u(rng)) * M_PI / 180, phi = 2 * M_PI * u(rng), size = 0.6 + 1.2 * u(rng);
  const Vec3 n = -Vec3(std::sin(a) * std::cos(phi), std::sin(a) * std::sin(phi), std::cos(a));  // facing down
  const Vec3 e1 = n.cross(Vec3::UnitX()).normalized(), e2 = n.cross(e1);
  const Vec3 c(2 * u(rng) - 1, 2 * u(rng) - 1, 4 + u(rng));
  // Counter-clockwise about n.
  b.add_emitter(
      "light",
      {c - size * e1 - size * e2, c + size * e1 - size * e2, c + size * e1 + size * e2, c - size * e1 + size * e2},
      RGB::Constant(10), "light");
  return b.build();
}

inline bool interpenetrates(const Scene& s) {
  for (const std::string& w : s.warnings)
    if (w.find("interpenetrat") != std::string::npos) return true;
  return false;
}

inline bool have_shared_scenes() { return std::filesystem::exists(shared_dir() + "/scenes/peer-models"); }

// The scenes the oracles run on: builtins, the shared peer models (skipped when absent) and
// random blocks.
inline std::vector<std::string> oracle_scene_names(bool shared) {
  std::vector<std::string> names{"builtin:simple", "builtin:table", "builtin:desk", "builtin:cornell"};
  if (shared)
    for (const char* m : {"adjacent", "contact-shadow", "coplanar", "cube", "four-boxes", "eee-test", "light-split"})
      names.push_back(shared_dir() + "/scenes/peer-models/" + m + ".obj");
  return names;
}

}  // namespace penumbra::testing
