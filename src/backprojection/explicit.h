// Explicit backprojection (paper §2 "Computing the backprojection instance" and §4): the exact
// visible part of an emitter from a point P, computed from scratch, the oracle every later
// method (the incremental backprojection of §4.1, the mesh faces' lists) is compared to.
//
// Method, for emitter E with plane Π and a point P strictly in front of it:
//  1. Blockers: RayTracer::polygons_in_pyramid(P, E) — every polygon that may meet the pyramid
//     with apex P and base E (conservative BVH query). Skipped: polygons whose plane passes
//     through P (within 1e-9 of the scene size: the receiver P lies on; a face seen edge-on
//     projects to a segment), polygons lying on or behind Π (all vertices within 1e-9 of the
//     scene size of Π or behind it: a ceiling around an embedded light does not block it), the
//     front faces of closed objects wholly in front of Π (their back faces cast the same shadow),
//     and polygons whose projection, computed in double with loosened clips, is separated from
//     E by more than 1e-7 of B's size (a filter only: whatever may touch E goes on exactly).
//  2. Projection through P, exactly. In the 2-D frame of Π (dropping the dominant axis of its
//     normal, so frame coordinates of a point of Π are two of its own coordinates), the central
//     projection x -> P + (x - P) d_P / (d_P - h(x)) (h = height above Π) is the affine map
//     x -> (U, V, W) = (P_u w + (x_u - P_u) d_P, P_v w + (x_v - P_v) d_P, w), w = d_P - h(x),
//     followed by (U/W, V/W). Each blocker, as a homogeneous polygon, is clipped (Sutherland–
//     Hodgman with exact signs) by W <= d_P (the part in front of Π) and by the cone from P over a
//     box B strictly containing E; inside that cone W > 0, so the projection is a bounded simple
//     polygon. All of this is in CGAL's Exact_predicates_exact_constructions_kernel: inputs are
//     the doubles of the scene, every constructed number is an exact rational. Before
//     projecting, a blocker vertex within 1e-9 of the scene size of a polygon plane through P
//     (the receiver, faces coplanar with it; explicit_filtered.h, planes_through) is moved onto
//     that plane taken exactly through P, so the edges lying in it project onto one line
//     exactly, as the coplanar geometry does (a turned desk's drawer front, its neighbours'
//     edges and the handles' backs are coplanar only to ~1e-16, and their projections' order
//     across that line, which named it and opened or closed a handle's shadow onto it, changed
//     from point to point of a face).
//  3. Booleans: faces of one object whose projections share an edge (same EdgeId, identical
//     exact endpoints, traversed oppositely, so on opposite sides) are first spliced into one
//     loop; as 1-chains the loop is the sum of the faces' boundaries, so when it is simple the
//     faces tile exactly the region it bounds (otherwise the faces are kept separate). This only
//     spares the Booleans the degeneracies of shared edges. Then E minus the union of the
//     projections, with CGAL Polygon_set_2 on the exact kernel (exact arrangement of segments).
//  4. Labels: every edge of the result lies on the supporting line of an emitter edge or of a
//     projected blocker edge; it is matched exactly (Segment_2::has_on of both endpoints, with a
//     collinear-only fallback for an edge that spans several collinear sources). A blocker edge
//     piece is labelled with its scene EdgeId; a piece made by the clip W = d_P (a blocker
//     crossing Π) with the plane trace id of its polygon (bp_element.h); pieces made by the cone
//     lie on B's boundary, outside E, and never appear. When several sources are collinear
//     (P on an event surface), the label is chosen by priority: emitter edge, then the smallest
//     scene EdgeId, then the smallest trace. Vertices between two collinear result edges are
//     removed (they are not crossings of two lines) unless they are emitter vertices, and so is
//     a spike or sliver along one line: a piece shorter than 1e-9 of the frame between two edges
//     on one line (the same source, or two scene edges in one plane through P) — the rounding of
//     coplanar input, a turned desk's fronts in one plane to ~1e-16 —, with its two vertices (a
//     loop that is only such a sliver is dropped). Each
//     remaining vertex is the crossing of its two incident lines, which gives its bp-element:
//     two emitter edges -> type 1, emitter edge and scene line -> type 2, two scene lines -> 3.
// Exactness: given the double inputs, every predicate (clip sides, orientations, the Boolean
// operations' arrangement, the label matching) is decided exactly, so degenerate configurations
// (projected edges through emitter vertices, collinear or touching blockers, P on a shadow
// boundary) get the same topology as exact geometry would. The only tolerances are the two skip
// rules of step 1, step 2's vertices put on a plane through P and step 4's lines in one plane
// through P (which read coplanar input as the robustness policy does) and the final conversion
// of vertex positions to double.
//
// Steps 2–4 are first tried by the filtered path (explicit_filtered.h: double arithmetic with
// rigorous error bounds, an overlay instead of CGAL's Booleans), which gives up, leaving the
// point to the exact computation above, wherever a bound cannot decide a sign; so the results
// are the exact ones either way, and most points never construct an exact number.
//
// compute() is const and thread-safe: all state is per call; the scene and ray tracer are read.
#pragma once
#include <vector>

#include "accel/ray_tracer.h"
#include "backprojection/instance.h"
#include "scene/scene.h"

namespace penumbra {

// Per object, computed once per scene: +1 when it is closed with its polygons facing outward, -1
// closed facing inward, 0 otherwise. Closed means one connected surface (through shared edges)
// of at least four polygons, every edge of which is shared by exactly two of its polygons
// traversing it in opposite directions (so one orientation holds for all of it), with a
// non-zero signed volume, whose sign gives the orientation. The explicit backprojection projects
// only the back faces of a closed object wholly in front of the emitter (step 1).
std::vector<int> closed_object_orientations(const Scene& scene);

class ExplicitBackprojector {
 public:
  struct Stats {
    long points = 0;
    long blockers_tested = 0;     // polygons the pyramid query returned
    long blockers_projected = 0;  // of those, clipped and projected into the Booleans
    long nodes_visited = 0;       // BVH nodes of the pyramid queries
    long exact_computations = 0;  // points that needed the Booleans (others were fully lit or covered)
    long filtered = 0;            // points the filtered path answered (explicit_filtered.h)
    Stats& operator+=(const Stats& o) {
      points += o.points;
      blockers_tested += o.blockers_tested;
      blockers_projected += o.blockers_projected;
      nodes_visited += o.nodes_visited;
      exact_computations += o.exact_computations;
      filtered += o.filtered;
      return *this;
    }
  };

  ExplicitBackprojector(const Scene& scene, const RayTracer& tracer);

  // The backprojection instance of `emitter` at P, canonicalized (instance.h). Empty when P is
  // behind or on the emitter plane. `stats`, when given, is incremented.
  BackprojectionInstance compute(EmitterId emitter, const Vec3& P, Stats* stats = nullptr) const;

  // irradiance(compute(e, P), ...) summed over all emitters.
  RGB irradiance(const Vec3& P, const Vec3& n, Stats* stats = nullptr) const;

  const Scene& scene() const { return scene_; }

  // Whether compute() tries the filtered path first (explicit_filtered.h; on by default). Off,
  // every point goes the exact CGAL way: the oracle the filtered path is tested against.
  void set_filtered_path(bool on) { filtered_path_ = on; }

 private:
  // Per emitter: its 2-D frame and, per object, whether only the object's back faces need be
  // projected (a closed, consistently oriented object lying wholly in front of the emitter:
  // every blocked ray leaves it through a back face before reaching the emitter, so the union
  // of the back faces' projections is the object's shadow on the emitter). Closed means one
  // connected surface whose every edge has two faces traversing it in opposite directions.
  struct EmitterData {
    std::vector<Vec2> v2;  // emitter vertices in its frame
    bool convex = false;
    double bu0 = 0, bu1 = 0, bv0 = 0, bv1 = 0;  // box B, strictly containing the emitter
    std::vector<char> back_faces_only;          // per object
  };
  const Scene& scene_;
  const RayTracer& tracer_;
  double tol_;                           // 1e-9 of the scene size
  std::vector<int> object_orientation_;  // closed_object_orientations(scene_)
  std::vector<EmitterData> emitters_;
  bool filtered_path_ = true;
};

}  // namespace penumbra
