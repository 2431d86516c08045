// The bake (paper §5.2, Fig. 10c): the interpolant domains subdivided into triangles until the
// interpolant is within a tolerance of its linear interpolation, with the outgoing radiance
// rho*E/pi at their vertices, ready for Gouraud shading (today: a glTF file, io/gltf.h).
//
// Each side of each receiver polygon that receives light starts from the domains of its first
// receiver record: a tensor-product rectangle as two triangles, a quadratic triangle as itself.
// A triangle is split 1-to-4 while, at its edge midpoints or centroid, the luminance of rho*E/pi
// (all emitters) differs from the linear interpolation of its corners by more than max_error
// times the side's peak. Vertex values come from the element being subdivided (for the first
// emitter) plus the other emitters' interpolants at the point, so a vertex on a D0 line carries
// the value of its own side. Sides that receive nothing (the back of one-sided polygons, which
// `render` shows black) are ear-clipped and black. Emitters become emissive polygons.
#pragma once
#include <array>
#include <string>
#include <vector>

#include "interp/interpolants.h"
#include "scene/scene.h"

namespace penumbra {

struct BakeOptions {
  double max_error = 0.005;  // relative to each receiving side's peak radiance
  int max_depth = 8;         // 1-to-4 splits of one domain triangle
  int threads = 0;           // 0: all cores; the output does not depend on it
};

// One receiver object's triangles (positions in scene coordinates, the receiving side's normal,
// linear outgoing radiance), counter-clockwise about the normal.
struct BakedMesh {
  std::string name;
  std::vector<std::array<float, 3>> positions, normals, colours;
  std::vector<uint32_t> indices;
  // Per triangle: the polygon it lies on and the side's normal sign (+1 front, -1 back).
  std::vector<PolygonId> polygon;
  std::vector<signed char> side;
  size_t triangles() const { return indices.size() / 3; }
};

struct BakedEmitter {
  std::string name;
  std::vector<std::array<float, 3>> positions;  // triangles, 3 per, front-facing
  Vec3 normal;
  RGB radiance;
};

struct BakedScene {
  std::vector<BakedMesh> meshes;  // one per object with polygons
  std::vector<BakedEmitter> emitters;
  std::vector<Camera> cameras;
  Vec3 up = Vec3::UnitZ();    // the first camera's up: glTF viewers expect +Y
  double extent = 1;          // scene bounding-box diagonal (camera clip planes)
  double radiance_scale = 1;  // max vertex radiance (glTF COLOR_0 = colour / scale)
  double exposure = 1;        // what `render -o X.png` would apply (set by the caller)
  long triangles() const;
};

struct BakeStats {
  long triangles = 0, lit_triangles = 0, domain_triangles = 0, vertices = 0;
  double time_s = 0;
};

BakedScene bake(const Scene& scene, const InterpolantSet& set, const BakeOptions& options, BakeStats* stats);

// Outgoing radiance interpolated in the baked triangle t of mesh m at p (barycentric).
RGB baked_value(const BakedMesh& m, size_t t, const Vec3& p);

}  // namespace penumbra
