// The filtered path of the explicit backprojection (explicit.h): the same visible part of the
// emitter from P, with every sign decided in double arithmetic with a rigorous error bound, and
// no exact number, CGAL arrangement or Boolean operation. It handles the generic configuration
// a face's interior point sees (blocker projections in general position relative to each other
// and to the emitter, apart from the shared vertices and edges of one object's faces, which are
// recognized by their scene ids, not by their coordinates). Whenever a bound cannot decide a sign
// (a projected vertex on a line, collinear edges of different features, a boundary touching
// itself at a point) it gives up and the exact path of explicit.cpp decides; so its answers are
// those of the exact path.
//
// Method (explicit.h steps 2–4, in another form): each blocker is projected and clipped as in
// the exact path, in homogeneous coordinates with error bounds. The boundary of E minus the
// union of the projections is found by an overlay: every edge (of E and of the projections) is
// split at its proper crossings with the others; a piece belongs to the boundary when the
// visible region (inside E, outside every projection) lies on exactly one side of it, which is
// read from the piece's own polygons' orientations and, for the others, a point-in-polygon test
// of its midpoint. The pieces are chained into loops (outer loops counter-clockwise in the
// frame, holes clockwise, as CGAL's Polygon_set_2 gives them), consecutive pieces of one edge
// are joined, and each vertex takes the bp-element of its two lines with the exact path's rules.
#pragma once
#include <cstdint>
#include <optional>
#include <vector>

#include "backprojection/instance.h"
#include "geometry/polygon.h"
#include "scene/scene.h"

namespace penumbra {

// The line a boundary piece of the visible part lies on. Lower kind = higher priority when
// collinear sources compete (explicit.h step 4).
struct ExplicitLabel {
  enum Kind : uint8_t { EmitterEdge = 0, SceneEdge = 1, Trace = 2, Unknown = 3, Cone = 4 };
  Kind kind = Unknown;
  int id = -1;  // emitter edge index, EdgeId, or PolygonId of the trace
  friend bool operator==(const ExplicitLabel&, const ExplicitLabel&) = default;
};
inline bool better(const ExplicitLabel& a, const ExplicitLabel& b) {
  return a.kind != b.kind ? a.kind < b.kind : a.id < b.id;
}

// The bp-element of a vertex of the visible part where its boundary arrives along line `in` and
// leaves along `out` (type 1 for two emitter edges: their common vertex, a = -1 when they are
// not adjacent).
BpElement element_of(const Emitter& em, const ExplicitLabel& in, const ExplicitLabel& out);

// The output step of Sutherland–Hodgman with per-edge labels (labels[k] labels the edge leaving
// vertex k), shared by the exact and the filtered clip so both label alike: given each vertex's
// sign sg[k] of the clip function (keep <= 0), appends the kept polygon to op/ol; a new piece
// along the clip line gets `cut`, and `cross(a, b)` makes the crossing on edge a -> b.
template <class P, class SG, class Cross>
void emit_clipped(const std::vector<P>& pts, const SG& sg, const std::vector<ExplicitLabel>& labels,
                  const ExplicitLabel& cut, Cross cross, std::vector<P>& op, std::vector<ExplicitLabel>& ol) {
  const size_t n = pts.size();
  for (size_t a = 0; a < n; ++a) {
    const size_t b = (a + 1) % n;
    if (sg[a] <= 0) {
      op.push_back(pts[a]);
      if (sg[b] <= 0) {
        ol.push_back(labels[a]);
      } else if (sg[a] < 0) {
        ol.push_back(labels[a]);
        op.push_back(cross(a, b));
        ol.push_back(cut);
      } else {
        ol.push_back(cut);
      }
    } else if (sg[b] < 0) {
      op.push_back(cross(a, b));
      ol.push_back(labels[a]);
    }
  }
}

// Whether scene edges a and b lie in one plane through P within tol, so that their projections
// through P lie on one line and a vertex of the visible part between them is straight (a
// receiver's own corner on its horizon line: the exact sign of its kink is the rounding of the
// input, which changed with the scene's scale; docs/ARCHITECTURE.md, robustness policy). The
// plane is that of a and the end of b farthest from a's line (the plane of P and an edge is
// ill-conditioned for P near the edge); edges on one line count too. Both paths drop such
// vertices.
bool on_one_projected_line(const Scene& scene, const Vec3& P, double tol, const ExplicitLabel& a,
                           const ExplicitLabel& b);

// The planes through P that scene vertices are put on before projecting (explicit.h step 2): one
// per polygon plane P lies on within tol (the receiver, and faces coplanar with it), polygons
// whose normals agree within 1e-9 counted once, under the normal of the smallest PolygonId
// (so the choice does not depend on which of them the rounding puts nearer P). Each plane is
// taken exactly through P. Edges lying in such a plane project onto its one trace line: put
// there exactly, their projections are collinear for the Booleans, and the visible part and its
// names are those the coplanar geometry has (not the 1e-16 strips and kinks the rounding of a
// turned scene leaves between them, which changed from point to point of a face).
std::vector<Vec3> planes_through(const Scene& scene, const Vec3& P, double tol, const std::vector<PolygonId>& candidates);

// The plane (index into `planes`) that scene vertex x is put on: the first within tol of x, -1
// for none. Both paths decide it with this one double computation.
int plane_of_vertex(const std::vector<Vec3>& planes, const Vec3& P, double tol, const Vec3& x);

// What the filtered path needs of the exact path's set-up (explicit.cpp): the emitter in its
// frame, box B, the plane offset and skip tolerance of step 1.
struct FilteredFrame {
  const Scene& scene;
  const Emitter& emitter;
  EmitterId emitter_id;
  DropAxisFrame axes;
  Vec3 P;
  double e_off;               // emitter plane: normal . x = e_off (vertex 0)
  double tol;                 // 1e-9 of the scene size
  double bu0, bu1, bv0, bv1;  // box B, strictly containing the emitter
  double cone_reach;          // >= the largest distance from P to a corner of B
  const std::vector<Vec3>& planes;  // planes_through(P): vertices within tol are put on them
};

// The visible part of the (hole-free) emitter from P when every sign is decided by its filter,
// not yet canonicalized; nullopt when some sign is not (then the exact path must answer).
// `blockers` are the polygons step 1 keeps, in the exact path's order. `projected` counts those
// whose projection is not empty, `overlay` is set when the overlay was needed.
std::optional<BackprojectionInstance> filtered_backprojection(const FilteredFrame& fr,
                                                              const std::vector<PolygonId>& blockers, long& projected,
                                                              bool& overlay);

}  // namespace penumbra
