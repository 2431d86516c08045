// The scene model: planar polygons grouped into objects, with shared vertices and
// edges, plus emitters and cameras. Every later stage (events, mesh generators, bp-elements of
// §2 of the paper) refers to scene features by the stable integer ids defined here.
#pragma once
#include <string>
#include <vector>

#include "geometry/vec.h"

namespace penumbra {

using VertexId = int;
using EdgeId = int;
using PolygonId = int;
using ObjectId = int;
using EmitterId = int;

// A scene edge: the segment between two welded vertices, shared by the polygons of one object
// that have it on their boundary. v0 < v1 always.
struct Edge {
  VertexId v0 = -1, v1 = -1;
  ObjectId object = -1;
  std::vector<PolygonId> polygons;  // 1 = boundary edge of an open surface, 2 = interior edge
};

// A planar polygon (convex or not, no self-intersection), counter-clockwise about `normal`.
// edges[i] joins vertices[i] and vertices[(i+1) % n].
struct Polygon {
  std::vector<VertexId> vertices;
  std::vector<EdgeId> edges;
  ObjectId object = -1;
  Vec3 normal = Vec3::UnitZ();  // unit, right-hand rule on the vertex order
  double offset = 0.0;          // plane: normal . x = offset
  double area = 0.0;
};

struct Object {
  std::string name;
  RGB reflectance = RGB::Constant(0.5);
  bool two_sided = false;  // receives light on both sides (default for OBJ input)
  std::vector<PolygonId> polygons;
};

// A diffuse planar emitter with uniform radiance, emitting on its front (CCW normal) side.
// Emitters are not blockers. Its region is bounded by loops of `vertices`: the outer loop
// vertices[0, hole_begin[0]) counter-clockwise about `normal`, then each hole loop
// vertices[hole_begin[h], hole_begin[h+1]) clockwise, so the emitter lies left of every edge
// (a light merged from faces around a hole, scene/builder.h). Emitter vertex i and emitter edge i
// (from vertex i to next(i) of its loop) are the features of bp-elements of type 1 and 2.
struct Emitter {
  std::string name;
  std::vector<Vec3> vertices;
  std::vector<int> hole_begin;  // increasing; empty for a simple polygon
  Vec3 normal = -Vec3::UnitZ();
  double offset = 0.0;
  double area = 0.0;  // of the region (outer minus holes)
  RGB radiance = RGB::Zero();

  int loops() const { return 1 + int(hole_begin.size()); }
  int loop_begin(int l) const { return l == 0 ? 0 : hole_begin[size_t(l) - 1]; }
  int loop_end(int l) const { return size_t(l) < hole_begin.size() ? hole_begin[size_t(l)] : int(vertices.size()); }
  int loop_of(int i) const {
    int l = 0;
    while (size_t(l) < hole_begin.size() && i >= hole_begin[size_t(l)]) ++l;
    return l;
  }
  // The vertex after / before i on its loop (the other end of edge i / the start of the edge ending at i).
  int next(int i) const {
    if (hole_begin.empty()) return i + 1 < int(vertices.size()) ? i + 1 : 0;
    const int l = loop_of(i);
    return i + 1 < loop_end(l) ? i + 1 : loop_begin(l);
  }
  int prev(int i) const {
    if (hole_begin.empty()) return i > 0 ? i - 1 : int(vertices.size()) - 1;
    const int l = loop_of(i);
    return i > loop_begin(l) ? i - 1 : loop_end(l) - 1;
  }
  std::vector<Vec3> loop(int l) const { return {vertices.begin() + loop_begin(l), vertices.begin() + loop_end(l)}; }
  // The outer loop alone (every vertex of the region lies within it).
  std::vector<Vec3> outer() const { return loop(0); }
};

// Unoccluded irradiance at P (normal n) from an emitter: radiance * F(emitter polygon)
// (geometry/irradiance.h), and 0 when P is behind or on the emitter's plane.
RGB irradiance_from_emitter(const Emitter& emitter, const Vec3& P, const Vec3& n);

struct Camera {
  std::string name = "default";
  Vec3 eye = Vec3(0, -5, 1);
  Vec3 target = Vec3::Zero();
  Vec3 up = Vec3::UnitZ();
  double fov_deg = 50.0;  // vertical field of view
};

struct Scene {
  std::string source;  // file name or builtin:NAME, for messages
  std::vector<Vec3> vertices;
  std::vector<Edge> edges;
  std::vector<Polygon> polygons;
  std::vector<Object> objects;
  std::vector<Emitter> emitters;
  std::vector<Camera> cameras;  // never empty after loading: a default view is added
  std::vector<std::string> warnings;

  Bounds3 bounds() const;  // of polygons and emitters
  Vec3 vertex(const Polygon& p, int i) const { return vertices[p.vertices[i]]; }
  bool receives_on_back(PolygonId p) const { return objects[polygons[p].object].two_sided; }
  const Camera* camera(const std::string& name) const;
};

}  // namespace penumbra
