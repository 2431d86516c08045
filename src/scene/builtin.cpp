// Built-in procedural scenes. Everything is generated from constants (no random
// numbers except a fixed integer hash for office-N), so two builds are identical.
//  - simple: the paper's Table 3 "simple scene": a parallelepiped floating over a floor under a
//    triangular light placed so that no plane of a box face cuts the light (only emitter EV
//    events). 18 polygons + the light = the paper's n = 19.
//  - table, desk, desk-chair, 2desks, 2desks-2chairs: office interiors after the paper's
//    Tables 1-2 (n = 55, 187, 331, 349, 601), z up, metres.
//  - cornell: the Cornell box, measured geometry from the Cornell Program of Computer Graphics
//    data page, millimetres, y up.
//  - office-N: N desk+chair sets on a grid under several ceiling lights, furniture faces
//    subdivided 2x2 (about 1,160 polygons per set).
#include "scene/builtin.h"

#include <cmath>
#include <cstdint>

#include "scene/builder.h"
#include "scene/builtin_parts.h"

namespace penumbra {
namespace {

using builtin::Parts;

const RGB kWall(0.75, 0.75, 0.72), kFloor(0.45, 0.42, 0.38);

Eigen::Affine3d place(double x, double y, double angle_deg) {
  return Eigen::Translation3d(x, y, 0) * Eigen::AngleAxisd(angle_deg * M_PI / 180.0, Vec3::UnitZ());
}

Camera camera(const std::string& name, const Vec3& eye, const Vec3& target, const Vec3& up, double fov) {
  Camera c;
  c.name = name;
  c.eye = eye;
  c.target = target;
  c.up = up;
  c.fov_deg = fov;
  return c;
}

Scene make_simple() {
  SceneBuilder b("builtin:simple");
  const ObjectId floor = b.add_object("floor", RGB::Constant(0.7), false);
  // Floor 8 x 6 as a 4 x 3 grid of quads.
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 4; ++i) {
      const double x0 = -4 + 2 * i, x1 = x0 + 2, y0 = -3 + 2 * j, y1 = y0 + 2;
      b.add_polygon(floor, {{x0, y0, 0}, {x1, y0, 0}, {x1, y1, 0}, {x0, y1, 0}}, "");
    }
  // The parallelepiped: 1.2 x 0.8 x 0.5, floating from z = 1 to 1.5, turned 25 degrees.
  Parts p{b};
  p.xf = place(0, 0, 25);
  p.box_object("parallelepiped", RGB::Constant(0.6), {-0.6, -0.4, 1.0}, {0.6, 0.4, 1.5});
  // Light at z = 3, beyond the box on both of its horizontal axes (u > 0.6, v > 0.4 in the box
  // frame) and above its top: no face plane cuts it. Clockwise seen from above = facing down.
  b.add_emitter("light", {p.at({1.2, 0.9, 3.0}), p.at({1.4, 1.5, 3.0}), p.at({1.8, 1.0, 3.0})}, RGB::Constant(10.0),
                "");
  b.add_camera(camera("default", {0.5, -8.0, 5.0}, {0.0, 0.0, 0.6}, Vec3::UnitZ(), 45));
  return b.build();
}

Scene make_table() {
  SceneBuilder b("builtin:table");
  builtin::add_room(b, "room", kWall, {0, 0, 0}, {5, 4, 3}, 3, 3, 1, 1);
  Parts p{b};
  const RGB wood(0.55, 0.40, 0.25);
  p.box_object("table-top", wood, {1.9, 1.5, 0.72}, {3.1, 2.5, 0.77});
  // Four splayed legs: 5 cm square under the top corners, feet 6 cm further out.
  const double lx[2] = {1.95, 3.0}, ly[2] = {1.55, 2.4};
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      const double sx = i ? 0.06 : -0.06, sy = j ? 0.06 : -0.06;
      p.sheared(p.object("table-leg-" + std::to_string(2 * j + i), wood), lx[i] + sx, lx[i] + sx + 0.05, ly[j] + sy,
                ly[j] + sy + 0.05, 0, 0.72, -sx, -sy);
    }
  // A book turned 20 degrees and a wedge (bookend) on the table.
  Parts q{b};
  q.xf = place(2.3, 1.9, 20);
  q.box_object("book", RGB(0.6, 0.1, 0.1), {-0.15, -0.11, 0.77}, {0.15, 0.11, 0.81});
  p.extrude(p.object("wedge", RGB(0.3, 0.4, 0.6)), {{2.6, 2.2, 0.77}, {2.9, 2.2, 0.77}, {2.6, 2.2, 0.95}},
            {0, 0.15, 0});
  builtin::add_ceiling_light(b, "ceiling-light", 2.1, 2.7, 1.9, 2.3, 2.99, RGB::Constant(20.0));
  b.add_camera(camera("default", {2.5, 0.15, 1.7}, {2.5, 2.0, 0.6}, Vec3::UnitZ(), 60));
  return b.build();
}

// Desk scenes: a 5 x 4 m room (7 x 5 m with two desks), 2.8 m high, one rectangular light.
// light_scale > 1: the light grown about its centre by that factor in both directions (the
// paper's "Src 2" rows of Table 2: a bigger source that more non-emitter surfaces cut).
Scene make_desks(const std::string& name, int desks, int chairs, double light_scale = 1.0) {
  SceneBuilder b("builtin:" + name);
  const double w = desks == 1 ? 5.0 : 7.0, d = desks == 1 ? 4.0 : 5.0, h = 2.8;
  if (desks == 1)
    builtin::add_room(b, "room", kWall, {0, 0, 0}, {w, d, h}, 4, 5, 1, 1);
  else
    builtin::add_room(b, "room", kWall, {0, 0, 0}, {w, d, h}, 4, 4, 1, 1);
  const double xs[2] = {desks == 1 ? 1.8 : 1.0, 4.4};
  for (int i = 0; i < desks; ++i) {
    Parts p{b};
    p.xf = place(xs[i], 2.6, 0);
    p.prefix = desks > 1 ? "desk" + std::to_string(i) + "/" : "";
    builtin::add_desk(p);
    if (i < chairs) {
      Parts c{b};
      c.xf = place(xs[i] + 0.7, 2.15, i == 0 ? -12 : 15);
      c.prefix = desks > 1 ? "chair" + std::to_string(i) + "/" : "";
      // With two chairs, the second has no arms (keeps 2desks-2chairs near the paper's 601).
      builtin::add_chair(c, i == 0);
    }
  }
  {
    double x0 = 1.9, x1 = 2.9, y0 = 2.3, y1 = 2.8;
    if (desks != 1) x0 = 2.9, x1 = 4.1, y0 = 2.3, y1 = 2.9;
    if (light_scale != 1.0) {
      const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1), rx = 0.5 * (x1 - x0) * light_scale,
                   ry = 0.5 * (y1 - y0) * light_scale;
      x0 = cx - rx, x1 = cx + rx, y0 = cy - ry, y1 = cy + ry;
    }
    builtin::add_ceiling_light(b, "ceiling-light", x0, x1, y0, y1, h - 0.01, RGB::Constant(15.0));
  }
  // Both desks, both chairs and their shadows in view (tests/scene/builtin_camera_test.cpp): two
  // desks along the back wall fit a moderate field of view only from a high front corner.
  if (desks == 1)
    b.add_camera(camera("default", {w / 2, 0.15, 1.7}, {w / 2, 2.9, 0.6}, Vec3::UnitZ(), 60));
  else
    b.add_camera(camera("default", {0.1, 0.1, h - 0.15}, {3.2, 3.3, -0.3}, Vec3::UnitZ(), 58));
  return b.build();
}

// The Cornell box (https://www.graphics.cornell.edu/online/box/data.html), y up, mm. The left
// wall's measured corners are not coplanar (3 mm): it is split into two triangles. The ceiling
// is cut around the light's opening (8 quads) so that the light, which lies in the ceiling
// plane, does not overlap a receiver. The blocks are as published: 5 faces, open at the bottom.
Scene make_cornell() {
  SceneBuilder b("builtin:cornell");
  const RGB white(0.725, 0.71, 0.68), red(0.63, 0.065, 0.05), green(0.14, 0.45, 0.091);
  auto obj = [&](const char* name, const RGB& refl, const std::vector<std::vector<Vec3>>& polys) {
    const ObjectId o = b.add_object(name, refl, false);
    for (const auto& p : polys) b.add_polygon(o, p, "");
  };
  obj("floor", white, {{{552.8, 0, 0}, {0, 0, 0}, {0, 0, 559.2}, {549.6, 0, 559.2}}});
  {
    const ObjectId o = b.add_object("ceiling", white, false);
    const double xs[4] = {0, 213, 343, 556}, zs[4] = {0, 227, 332, 559.2};
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) {
        if (i == 1 && j == 1) continue;  // the light's opening
        b.add_polygon(o,
                      {{xs[i], 548.8, zs[j]},
                       {xs[i + 1], 548.8, zs[j]},
                       {xs[i + 1], 548.8, zs[j + 1]},
                       {xs[i], 548.8, zs[j + 1]}},
                      "");
      }
  }
  obj("back-wall", white, {{{549.6, 0, 559.2}, {0, 0, 559.2}, {0, 548.8, 559.2}, {556, 548.8, 559.2}}});
  obj("right-wall", green, {{{0, 0, 559.2}, {0, 0, 0}, {0, 548.8, 0}, {0, 548.8, 559.2}}});
  obj("left-wall", red,
      {{{552.8, 0, 0}, {549.6, 0, 559.2}, {556, 548.8, 559.2}}, {{552.8, 0, 0}, {556, 548.8, 559.2}, {556, 548.8, 0}}});
  obj("short-block", white,
      {{{130, 165, 65}, {82, 165, 225}, {240, 165, 272}, {290, 165, 114}},
       {{290, 0, 114}, {290, 165, 114}, {240, 165, 272}, {240, 0, 272}},
       {{130, 0, 65}, {130, 165, 65}, {290, 165, 114}, {290, 0, 114}},
       {{82, 0, 225}, {82, 165, 225}, {130, 165, 65}, {130, 0, 65}},
       {{240, 0, 272}, {240, 165, 272}, {82, 165, 225}, {82, 0, 225}}});
  obj("tall-block", white,
      {{{423, 330, 247}, {265, 330, 296}, {314, 330, 456}, {472, 330, 406}},
       {{423, 0, 247}, {423, 330, 247}, {472, 330, 406}, {472, 0, 406}},
       {{472, 0, 406}, {472, 330, 406}, {314, 330, 456}, {314, 0, 456}},
       {{314, 0, 456}, {314, 330, 456}, {265, 330, 296}, {265, 0, 296}},
       {{265, 0, 296}, {265, 330, 296}, {423, 330, 247}, {423, 0, 247}}});
  b.add_emitter("light", {{343, 548.8, 227}, {343, 548.8, 332}, {213, 548.8, 332}, {213, 548.8, 227}}, RGB(17, 12, 4),
                "");
  // Published camera: focal length 35 mm, film 25 mm: fov = 2 atan(12.5 / 35) = 39.3 degrees.
  b.add_camera(camera("default", {278, 273, -800}, {278, 273, 0}, Vec3::UnitY(), 39.3));
  return b.build();
}

double hash01(uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return (x & 0xffffff) / double(0x1000000);
}

// office-N: sets on a grid of 2.5 m cells, one light per 2 x 2 cells.
Scene make_office(int n) {
  SceneBuilder b("builtin:office-" + std::to_string(n));
  const double cell = 2.5, h = 2.8;
  const int cols = static_cast<int>(std::ceil(std::sqrt(double(n))));
  const int rows = (n + cols - 1) / cols;
  const double w = cols * cell, d = rows * cell;
  builtin::add_room(b, "room", kWall, {0, 0, 0}, {w, d, h}, 2 * cols, 2 * rows, cols, rows);
  for (int i = 0; i < n; ++i) {
    const int c = i % cols, r = i / cols;
    const double turn = 20 * (hash01(2 * i + 1) - 0.5);        // desk: +-10 degrees
    const double chair_turn = 50 * (hash01(2 * i + 2) - 0.5);  // chair: +-25 degrees
    Parts p{b};
    // Desk centre (0.7, 0.35 local) at the cell's (1.25, 1.5).
    p.xf = place(c * cell + 1.25, r * cell + 1.5, turn) * Eigen::Translation3d(-0.7, -0.35, 0);
    p.sub = 2;
    p.prefix = "set" + std::to_string(i) + "/";
    builtin::add_desk(p);
    Parts q = p;
    q.xf = p.xf * place(0.7, -0.45, chair_turn);
    builtin::add_chair(q);
  }
  for (int j = 0; j < rows; j += 2)
    for (int i = 0; i < cols; i += 2) {
      const double cx = (i + std::min(2, cols - i) / 2.0) * cell, cy = (j + std::min(2, rows - j) / 2.0) * cell;
      builtin::add_ceiling_light(b, "light-" + std::to_string(i / 2) + "-" + std::to_string(j / 2), cx - 0.6, cx + 0.6,
                                 cy - 0.3, cy + 0.3, h - 0.01, RGB::Constant(12.0));
    }
  // From high in a front corner, looking down the diagonal: the front row's desks and their
  // shadows are seen from above instead of cut by the image edge.
  b.add_camera(camera("default", {0.1, 0.1, h - 0.15}, {0.6 * std::min(w, 12.0), 0.6 * std::min(d, 12.0), 0.0},
                      Vec3::UnitZ(), 76));
  return b.build();
}

}  // namespace

std::vector<BuiltinInfo> builtin_scenes() {
  return {
      {"simple", "paper Table 3: a parallelepiped floating over a floor under a triangular light (emitter EV only)"},
      {"table", "paper Table 1: a room with a table (splayed legs), a book and a wedge, one ceiling light"},
      {"desk", "paper Table 1: a room with one desk (drawers, monitor, lamp, books), one ceiling light"},
      {"desk-chair", "paper Table 1: the desk room with an office chair"},
      {"2desks", "paper Table 1: a larger room with two desks"},
      {"2desks-2chairs", "paper Table 1: two desks and two chairs (one without arms)"},
      {"cornell", "the Cornell box, published measured geometry (mm, y up), red left and green right walls"},
      {"office-N", "N desk+chair sets (faces subdivided 2x2) on a grid in a room with one light per 4 sets"},
  };
}

Scene make_builtin_scene(const std::string& name) {
  if (name == "simple") return make_simple();
  if (name == "table") return make_table();
  if (name == "desk") return make_desks(name, 1, 0);
  if (name == "desk-chair") return make_desks(name, 1, 1);
  if (name == "2desks") return make_desks(name, 2, 0);
  if (name == "2desks-2chairs") return make_desks(name, 2, 2);
  if (name == "cornell") return make_cornell();
  // The desk scenes with the light twice as wide and deep ("Src 2", paper Table 2).
  for (const char* d : {"desk", "desk-chair", "2desks", "2desks-2chairs"})
    if (name == std::string(d) + "-src2") {
      const bool two = name.rfind("2desks", 0) == 0;
      return make_desks(name, two ? 2 : 1, name.find("chair") == std::string::npos ? 0 : (two ? 2 : 1), 2.0);
    }
  if (name.rfind("office-", 0) == 0) {
    const std::string digits = name.substr(7);
    const bool ok =
        !digits.empty() && digits.size() <= 4 && digits.find_first_not_of("0123456789") == std::string::npos;
    const int n = ok ? std::stoi(digits) : 0;
    if (!ok || n < 1 || n > 1000) throw InputError("builtin:" + name + ": office-N needs N between 1 and 1000");
    return make_office(n);
  }
  std::string names;
  for (const BuiltinInfo& i : builtin_scenes()) names += (names.empty() ? "" : ", ") + i.name;
  throw InputError("builtin:" + name + ": unknown built-in scene (available: " + names + ")");
}

}  // namespace penumbra
