// Builds a Scene from raw polygons: welds coincident vertices (tolerance relative to
// the scene size), creates shared edge records with stable ids, computes planes and areas, and
// validates. Every loader (JSON, OBJ, builtin) goes through this one path.
//
// Tolerances (docs/SCENES.md):
//  - welding: two vertices of the same object closer than kWeldRelTol x (scene bounding-box
//    diagonal) become one vertex; vertices of different objects are never welded (objects that
//    touch are D0 contacts, not shared topology);
//  - a repeated consecutive vertex (closer than 1e-9 x polygon size) is dropped with a warning;
//  - zero area: area <= 1e-10 x size^2, where size = the polygon's bounding-box diagonal;
//  - non-planar: a vertex farther than kPlanarRelTol x size from the Newell plane.
#pragma once
#include <string>
#include <vector>

#include "scene/error.h"
#include "scene/scene.h"

namespace penumbra {

class SceneBuilder {
 public:
  static constexpr double kWeldRelTol = 1e-7;
  static constexpr double kPlanarRelTol = 1e-6;
  static constexpr double kAreaRelTol = 1e-10;

  // `source` names the input in messages ("room.json", "builtin:cornell").
  explicit SceneBuilder(std::string source);

  ObjectId add_object(const std::string& name, const RGB& reflectance, bool two_sided);
  // `where` locates the polygon in the input for messages ("line 12", "object 'crate'");
  // empty means "object 'NAME' polygon K".
  // Throws InputError on NaN/inf, < 3 vertices, zero area, non-planarity, self-intersection.
  void add_polygon(ObjectId object, const std::vector<Vec3>& vertices, const std::string& where);
  // As add_polygon, but lenient with real-world meshes (used for OBJ faces): a non-planar polygon
  // is split into triangles (ear clipping in its Newell plane) and a zero-area one is dropped,
  // each kind with one aggregated warning instead of an error.
  void add_polygon_lenient(ObjectId object, const std::vector<Vec3>& vertices, const std::string& where);
  // Axis-aligned box as 6 outward-facing quads (closed polyhedron).
  void add_box(ObjectId object, const Vec3& lo, const Vec3& hi, const std::string& where);
  // Hexahedron from 8 corners in the order of a box: corner index bit 0 = x, bit 1 = y,
  // bit 2 = z (c[0] = lo, c[7] = hi for an axis-aligned box). Faces must be planar
  // (parallelepipeds, frusta, sheared boxes); 6 outward quads.
  void add_hexahedron(ObjectId object, const Vec3 (&corners)[8], const std::string& where);
  // Throws InputError for a bad polygon or zero/negative/non-finite radiance. `holes`: loops
  // strictly inside the outer one, disjoint (either orientation; stored clockwise).
  void add_emitter(const std::string& name, const std::vector<Vec3>& vertices, const RGB& radiance,
                   const std::string& where, const std::vector<std::vector<Vec3>>& holes = {});
  void add_camera(const Camera& camera);
  void warn(const std::string& message);

  // Skip the pairwise interpenetration check in build() (it is O(n log n) with a grid, but a
  // builtin generator that proves non-interpenetration by construction may skip it).
  void set_check_interpenetration(bool on) { check_interpenetration_ = on; }

  const std::string& source() const { return source_; }
  int object_count() const { return static_cast<int>(scene_.objects.size()); }

  // Welds, builds edges, adds a default camera if none, checks that some receiver faces an
  // emitter (warning if not), warns about interpenetrating objects. Throws InputError when the
  // scene is empty of polygons or emitters.
  Scene build();

 private:
  [[noreturn]] void fail(const std::string& where, const std::string& problem) const;
  std::string locate(ObjectId object, const std::string& where) const;
  // The stages of build(), in order (tolerances from the scene size).
  void weld_polygons(double tol);
  void flush_polygon_warnings();
  void drop_emitters_facing_away(double tol);
  void warn_emitters_on_receivers(double diag, double tol);
  void warn_interpenetration(double diag, double tol);

  std::string source_;
  struct RawPolygon {
    ObjectId object;
    std::vector<Vec3> vertices;
    std::string where;
  };
  std::vector<RawPolygon> raw_;
  std::vector<int> polygons_per_object_;
  bool check_interpenetration_ = true;
  int triangulated_ = 0;  // non-planar polygons split into triangles (one aggregated warning)
  std::string first_triangulated_;
  int zero_area_dropped_ = 0;
  std::string first_zero_area_;
  int repeated_ = 0;  // polygons with repeated consecutive vertices (one aggregated warning)
  std::string first_repeated_;
  Scene scene_;
};

// Lights modelled as several faces (a disc fanned into triangles, a light box): faces that share
// an edge, traversed in opposite directions (consistently oriented), whose union is planar
// (every vertex within kPlanarRelTol of its Newell plane) and bounded by simple loops, become
// one polygon: its outer loop (counter-clockwise like the faces) and holes (clockwise), with
// vertices between collinear edges dropped (an annulus of triangles becomes one ring). Faces
// whose union has a pinch (two parts touching at a vertex) stay as they are. `weld` is the
// distance under which vertices are the same. Returns the polygons and, for each, the indices
// of the input faces it covers (in increasing order; output ordered by first face).
struct MergedFace {
  std::vector<Vec3> vertices;
  std::vector<int> faces;
  std::vector<std::vector<Vec3>> holes;
};
std::vector<MergedFace> merge_coplanar_faces(const std::vector<std::vector<Vec3>>& faces, double weld);

// The scene with emitter k translated by d, its plane and area recomputed from the moved
// vertices exactly as SceneBuilder computes them for an input emitter (the moving light, paper
// §5.2: a frame equals the scene loaded with the light there). Cameras stay as they are.
Scene with_emitter_translated(const Scene& scene, EmitterId k, const Vec3& d);

// The default view of a scene without cameras (also used by tools): inside near a wall when the
// scene is an enclosed room, else from outside looking at the centre. `up` is inferred from the
// emitters (opposite to their mean normal, snapped to an axis), +z when unclear.
Camera default_camera(const Scene& scene);

// Object pairs whose polygons interpenetrate: an edge of one object crossing the interior of a
// polygon of the other (touching, i.e. D0 contact, is not interpenetration). `tol` is absolute.
std::vector<std::pair<ObjectId, ObjectId>> interpenetrating_objects(const Scene& scene, double tol);

// Pairs (inner, outer): a vertex of `inner` lies strictly inside the closed, outward-facing
// object `outer` (every edge shared by 2 polygons, positive volume), for objects whose bounds lie
// within outer's. Catches objects buried inside others, which cross no polygon. Rooms (closed
// but facing inwards) contain nothing in this sense.
std::vector<std::pair<ObjectId, ObjectId>> objects_inside_solids(const Scene& scene, double tol);

}  // namespace penumbra
