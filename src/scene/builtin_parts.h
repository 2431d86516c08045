// Building blocks of the procedural built-in scenes: placed solids (boxes,
// parallelepipeds, frusta, prisms) with outward quads, optionally subdivided into grids without
// T-junctions, and rooms whose walls carry the floor and ceiling grid vertices so the whole room
// is one closed object with every edge shared by exactly two polygons.
#pragma once
#include <string>
#include <vector>

#include "scene/builder.h"

namespace penumbra::builtin {

// A placement (rotation about the vertical axis + translation) and a subdivision level applied
// to every part added through it.
struct Parts {
  explicit Parts(SceneBuilder& builder) : b(builder) {}
  SceneBuilder& b;
  Eigen::Affine3d xf = Eigen::Affine3d::Identity();
  int sub = 1;  // hexahedron faces become sub x sub grids of quads
  std::string prefix;

  Vec3 at(const Vec3& p) const { return xf * p; }
  ObjectId object(const std::string& name, const RGB& refl, bool two_sided = false) const {
    return b.add_object(prefix + name, refl, two_sided);
  }
  // Hexahedron from 8 local corners (bit 0 = x, bit 1 = y, bit 2 = z), faces subdivided into
  // (sub*mx) x (sub*my) x (sub*mz) grids along the three corner axes.
  void hex(ObjectId o, const Vec3 (&c)[8], int mx = 1, int my = 1, int mz = 1) const;
  void box(ObjectId o, const Vec3& lo, const Vec3& hi) const;
  // Horizontal rectangle [x0,x1]x[y0,y1] at z0, swept up to z1 while shifting by (dx, dy) and
  // optionally shrinking by `taper` on every side (frustum): slanted, non-axis-aligned faces.
  void sheared(ObjectId o, double x0, double x1, double y0, double y1, double z0, double z1, double dx, double dy,
               double taper = 0, int mx = 1, int my = 1, int mz = 1) const;
  // Prism: planar polygon (local) extruded along d (local); caps + side quads, not subdivided.
  void extrude(ObjectId o, std::vector<Vec3> poly, const Vec3& d) const;
  // New object made of one part.
  ObjectId box_object(const std::string& name, const RGB& refl, const Vec3& lo, const Vec3& hi) const {
    const ObjectId o = object(name, refl);
    box(o, lo, hi);
    return o;
  }
};

// A closed room [lo, hi] (z up) seen from inside: floor grid fx x fy quads, ceiling grid cx x cy,
// 4 walls whose bottom/top edges carry the grid vertices (no T-junctions).
ObjectId add_room(SceneBuilder& b, const std::string& name, const RGB& refl, const Vec3& lo, const Vec3& hi, int fx,
                  int fy, int cx, int cy);

// Horizontal rectangular emitter facing down at height z.
void add_ceiling_light(SceneBuilder& b, const std::string& name, double x0, double x1, double y0, double y1, double z,
                       const RGB& radiance);

// Furniture (local frame: floor at z = 0). Desk: front-left corner at the origin, 1.4 x 0.7 m,
// front towards -y. Chair: centred at the origin, facing +y.
void add_desk(const Parts& p, int drawers_per_pedestal = 3, bool with_books = true);
void add_chair(const Parts& p, bool with_arms = true);

}  // namespace penumbra::builtin
