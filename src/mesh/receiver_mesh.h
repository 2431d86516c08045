// The receiver mesh of Drettakis & Fiume 1994, §3.1 "An Extended Topological Data Structure":
// a planar subdivision of one receiver polygon (for one emitter) into which discontinuity
// curves are inserted one at a time as the surfaces are cast.
//
//  * Topology apart from geometry (CGAL Arrangement_2 style). Vertices, half-edges and faces
//    live in index arrays addressed by typed handles. Half-edges 2e and 2e+1 are the twins of
//    edge e (2e runs along the edge's curve). Each half-edge belongs to one connected component
//    of a face boundary (a "CCB"); a face has one outer CCB (none for the unbounded face) and any
//    number of inner CCBs (holes).
//  * The paper's intermediate configurations are ordinary states: a *lonely* edge (a chain
//    touching no face boundary) is an inner CCB of its face; a *dangly* edge (attached to a
//    boundary at one end, in no cycle) lies in the CCB it hangs from. Both have the same face on
//    their two sides. When a chain closes, the face it encloses is split off, and holes
//    (including lonely chains) are reassigned to whichever face now contains them.
//  * Curves (curve.h) are segments or x-monotone conic arcs kept symbolically (§3.3).
//  * insert(curve, generator, hint) runs in stages: the events where the curve meets the mesh,
//    clip (the pieces inside the receiver polygon), split (the crossed edges, and vertices for
//    the pieces' ends), place (merge with overlapping collinear / co-conic edges, else link a new
//    edge in). Generator lists change by one mechanism (merge on overlap, copy on split). The
//    hint is the paper's "last edge inserted" cache.
//  * Robustness policy: see docs/ARCHITECTURE.md, section "mesh/".
#pragma once
#include <compare>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "geometry/vec.h"
#include "mesh/curve.h"
#include "mesh/frame.h"
#include "mesh/generator.h"

namespace penumbra {

// Typed index handle (geometry-central style); i < 0 means "none".
template <class Tag>
struct MeshHandle {
  int i = -1;
  constexpr MeshHandle() = default;
  constexpr explicit MeshHandle(int idx) : i(idx) {}
  constexpr bool valid() const { return i >= 0; }
  constexpr explicit operator bool() const { return i >= 0; }
  auto operator<=>(const MeshHandle&) const = default;
};
using VertexHandle = MeshHandle<struct MeshVertexTag>;
using HalfedgeHandle = MeshHandle<struct MeshHalfedgeTag>;
using EdgeHandle = MeshHandle<struct MeshEdgeTag>;
using FaceHandle = MeshHandle<struct MeshFaceTag>;

// Light / penumbra / umbra classification of a face, read from its backprojection
// (backprojection/classify.h).
enum class FaceClass : unsigned char { Unknown, Light, Penumbra, Umbra };
// "light", "penumbra", "umbra" or "unknown": the names of the mesh file (docs/MESH_FORMAT.md).
constexpr const char* face_class_name(FaceClass c) {
  switch (c) {
    case FaceClass::Light:
      return "light";
    case FaceClass::Penumbra:
      return "penumbra";
    case FaceClass::Umbra:
      return "umbra";
    default:
      return "unknown";
  }
}

// The paper's lonely / dangly edges, and ordinary edges with two different faces.
enum class EdgeKind : unsigned char { Regular, Dangly, Lonely };

// Answer of point location (CGAL style: being on an edge or a vertex is a normal answer).
struct LocateResult {
  enum class Kind : unsigned char { Face, Edge, Vertex } kind = Kind::Face;
  FaceHandle face;          // Kind::Face
  HalfedgeHandle halfedge;  // Kind::Edge (either twin)
  VertexHandle vertex;      // Kind::Vertex
};

// Caller-owned scratch of point location. locate() reads the mesh only, so threads that each
// own a LocateScratch query one const mesh concurrently without a lock (the mesh renderer).
struct LocateScratch {
  std::vector<int> edges;  // candidate edges near the query point
};

// The last-inserted-edge cache (§3.1). `last` is the half-edge of the previous insertion that
// ends at its end vertex; a chain continuing there needs no search, and a new chain is located
// by walking from there along the connecting line.
struct InsertHint {
  HalfedgeHandle last;
  // Optional: the curve's source / target *is* this existing vertex (a vertex with the same
  // generators, §3.3.1: e.g. an E_eEE conic ending at the vertex whose tag produced it). The
  // end point is moved onto the vertex before insertion, whatever the rounding of the caller's
  // construction (it must lie within join_tolerance of it, else insert() throws).
  VertexHandle join_source, join_target;
};

struct InsertResult {
  std::vector<HalfedgeHandle> pieces;  // new half-edges along the curve, in curve order
  int merged = 0;                      // pieces that fell on existing edges (generators merged)
  int faces_crossed = 0;               // the paper's p for this insertion (= new pieces)
  InsertHint hint;                     // pass to the next insert() of the same chain
};

struct MeshStats {
  long insertions = 0;        // insert() calls
  long new_edges = 0;         // pieces inserted as new edges
  long merged_pieces = 0;     // pieces merged into existing (overlapping) edges
  long clipped_pieces = 0;    // pieces dropped outside the receiver polygon
  long faces_crossed = 0;     // sum of p over insertions
  long edge_splits = 0;       // existing edges split by crossings or T-junctions
  long face_splits = 0;       // chains closed: faces created
  long ccb_merges = 0;        // boundary components joined
  long hint_vertex_hits = 0;  // insertion started at the hint's end vertex (no search)
  long lonely_locates = 0;    // lonely chains that needed their face located
  long walks = 0;             // ...located by walking from the hint along the connecting line
  long walk_steps = 0;        // faces visited by those walks
  long point_locations = 0;   // ...located by vertical ray shooting (fallback / no hint)
  double average_p() const { return insertions ? double(faces_crossed) / insertions : 0.0; }
};

struct ReceiverMeshOptions {
  // Snap tolerance relative to the receiver's bounding-box diagonal (see ARCHITECTURE.md).
  double snap_relative = 1e-9;
  // InsertHint::join_source / join_target may move a curve's end point by at most this much
  // (relative to the receiver's bounding-box diagonal).
  double join_relative = 1e-5;
#ifndef NDEBUG
  bool validate_each_insert = true;
#else
  bool validate_each_insert = false;
#endif
  int polygon_id = -1;  // receiver polygon's scene id, stored in its boundary generators
  // Called when a chain closes and face `created` is split off `from` (attached data follows
  // one mechanism, like CGAL's after_split_face). Default: the new face copies class and
  // backprojection slot.
  std::function<void(FaceHandle from, FaceHandle created)> on_face_split;
};

class ReceiverMesh {
  friend struct ReceiverMeshTestAccess;  // tests/mesh: meshes corrupted on purpose for validate()

 public:
  using Options = ReceiverMeshOptions;

  // The receiver outline (simple polygon, convex or not, either orientation) in 2D.
  explicit ReceiverMesh(const std::vector<Vec2>& outline, Options opt = Options());
  // A receiver polygon given in 3D: its frame maps the outline to 2D.
  ReceiverMesh(const ReceiverFrame& frame, const std::vector<Vec3>& outline, Options opt = Options());

  const ReceiverFrame& frame() const { return frame_; }
  const std::vector<Vec2>& outline() const { return outline_; }
  double snap_tolerance() const { return eps_; }

  // ---- insertion (§3.1) ----
  InsertResult insert(const Curve& c, const Generator& g, const InsertHint& hint = InsertHint());
  InsertHint last_hint() const { return last_hint_; }
  const MeshStats& stats() const { return stats_; }
  void reset_stats() { stats_ = MeshStats(); }

  // ---- sizes (faces include the unbounded face outside the receiver) ----
  int num_vertices() const { return int(verts_.size()); }
  int num_edges() const { return int(edges_.size()); }
  int num_halfedges() const { return int(hes_.size()); }
  int num_faces() const { return int(faces_.size()); }
  FaceHandle unbounded_face() const { return FaceHandle(0); }
  // Faces inside the receiver: handles 1 .. num_faces() - 1, stable once created.
  std::vector<FaceHandle> bounded_faces() const;

  // ---- navigation ----
  VertexHandle origin(HalfedgeHandle h) const { return VertexHandle(hes_[h.i].origin); }
  VertexHandle target(HalfedgeHandle h) const { return VertexHandle(hes_[h.i ^ 1].origin); }
  HalfedgeHandle twin(HalfedgeHandle h) const { return HalfedgeHandle(h.i ^ 1); }
  HalfedgeHandle next(HalfedgeHandle h) const { return HalfedgeHandle(hes_[h.i].next); }
  HalfedgeHandle prev(HalfedgeHandle h) const { return HalfedgeHandle(hes_[h.i].prev); }
  FaceHandle face(HalfedgeHandle h) const { return FaceHandle(ccbs_[hes_[h.i].ccb].face); }
  EdgeHandle edge(HalfedgeHandle h) const { return EdgeHandle(h.i >> 1); }
  HalfedgeHandle halfedge(EdgeHandle e) const { return HalfedgeHandle(2 * e.i); }
  HalfedgeHandle out_halfedge(VertexHandle v) const { return HalfedgeHandle(verts_[v.i].out); }
  const Vec2& point(VertexHandle v) const { return verts_[v.i].p; }
  const std::vector<int>& tags(VertexHandle v) const { return verts_[v.i].tags; }
  // The vertex nearest p (within radius) whose tags include every tag in `tags` (sorted), or
  // none: how a caller finds "the vertex with the same generators" to join a curve to.
  VertexHandle find_vertex_with_tags(const std::vector<int>& tags, const Vec2& p, double radius) const;
  const Curve& curve(EdgeHandle e) const { return edges_[e.i].curve; }
  Curve curve(HalfedgeHandle h) const { return (h.i & 1) ? edges_[h.i >> 1].curve.reversed() : edges_[h.i >> 1].curve; }
  const GeneratorList& generators(EdgeHandle e) const { return edges_[e.i].gens; }
  EdgeKind edge_kind(EdgeHandle e) const;
  // The face across edge h from face(h).
  FaceHandle neighbour(HalfedgeHandle h) const { return face(twin(h)); }

  // ---- faces ----
  HalfedgeHandle outer_boundary(FaceHandle f) const;  // none for the unbounded face
  std::vector<HalfedgeHandle> holes(FaceHandle f) const;
  std::vector<HalfedgeHandle> boundary_halfedges(FaceHandle f) const;  // all CCBs
  FaceClass face_class(FaceHandle f) const { return faces_[f.i].cls; }
  void set_face_class(FaceHandle f, FaceClass c) { faces_[f.i].cls = c; }
  int backprojection(FaceHandle f) const { return faces_[f.i].bp; }
  void set_backprojection(FaceHandle f, int index) { faces_[f.i].bp = index; }

  // ---- queries ----
  // Locate p: walks from hint_face if p is in it, else vertical ray shooting (CGAL's
  // "walk"/"ray shooting" strategies behind one interface). On-edge/vertex within the snap
  // tolerance is reported as such.
  // Reads the mesh only (thread-safe on a const mesh); the scratch keeps a caller's repeated
  // queries free of allocation, the overload without it allocates its own.
  LocateResult locate(const Vec2& p, FaceHandle hint_face, LocateScratch& scratch) const;
  LocateResult locate(const Vec2& p, FaceHandle hint_face = FaceHandle()) const;
  // Area of a bounded face (outer minus holes; exact for segments, quadrature to ~1e-15 for
  // conic sides). The unbounded face reports 0.
  double area(FaceHandle f) const;
  // A point strictly inside f: midpoint of the widest interior interval over horizontal
  // scanlines chosen between the y-levels of the face's vertices (robust for thin, non-convex
  // and curved faces).
  Vec2 interior_point(FaceHandle f) const;
  // Boundary of f as closed polylines (outer first, then holes; arcs sampled n_per_arc times).
  std::vector<std::vector<Vec2>> boundary_polylines(FaceHandle f, int n_per_arc = 32) const;

  // Every invariant: twins, next/prev cycles, CCB/face consistency and orientation, rotation
  // order at vertices, no crossing edges, edges inside the receiver, Euler relation, canonical
  // generator lists. Returns "" when valid, else a description of the first failure.
  std::string validate() const;
  // The same answer as validate() on a mesh that was valid at the previous
  // validate_changes() (or at construction), in time proportional to the change: the linear
  // checks (links, CCB sizes and orientation, face areas, Euler) run on the whole mesh, the local
  // ones (rotation at vertices, crossings and touching of edges, holes of a face, edges and
  // vertices inside the receiver, curve ends, generator lists and tags) on what changed since —
  // new edges and vertices, split edges, edges whose generators merged, the vertices at their
  // ends and the faces on their sides — which is all an insertion can change them on. Caches
  // the arcs' ∮ y dx for area(). For callers that validate after every insertion (the fuzzer);
  // they should still run validate() once at the end.
  std::string validate_changes();

 private:
  struct VertexRec {
    Vec2 p;
    int out = -1;
    std::vector<int> tags;
  };
  struct HalfedgeRec {
    int origin = -1, next = -1, prev = -1, ccb = -1;
  };
  struct EdgeRec {
    Curve curve;
    GeneratorList gens;
    // curve.integral_y_dx() of an arc once validate_changes() has computed it (NaN: not yet);
    // area() uses it, so repeated validation integrates each arc once.
    double iydx = std::numeric_limits<double>::quiet_NaN();
  };
  struct CcbRec {
    int rep = -1, face = -1, size = 0, slot = -1;
    bool outer = false, alive = true;
  };
  struct FaceRec {
    int outer = -1;
    std::vector<int> inner;
    FaceClass cls = FaceClass::Unknown;
    int bp = -1;
  };
  struct DirKey {
    Vec2 t;
    double curv = 0;
    bool seg = true;
    Vec2 other;
    Curve c;  // the curve leaving the vertex (near-tangent directions are ordered on it)
  };
  struct Grid {
    Box2 box;
    int nx = 1, ny = 1;
    double cw = 1, ch = 1;
    std::vector<std::vector<int>> cells;
  };

  // A point where an inserted curve meets the mesh (insert's stage 1): at parameter u along
  // the curve; an existing vertex v (rank 0), a point splitting edge e (rank 1: a crossing or a
  // T-junction) or a free point (rank 2); r is its snap radius (larger for near-tangent
  // crossings). Stage 3 fills v for every event it keeps.
  struct CurveEvent {
    double u;
    int v;
    int e;
    Vec2 p;
    int rank;
    double r = 0;
  };

  void init(const std::vector<Vec2>& outline);
  // insert()'s stages, in order (see receiver_mesh.cpp)
  std::vector<CurveEvent> events_along(const Curve& c);
  std::vector<char> clip(const Curve& c, const std::vector<CurveEvent>& events);
  void split(std::vector<CurveEvent>& events, const std::vector<char>& keep);
  void place(const Curve& c, const Generator& g, const std::vector<CurveEvent>& events, const std::vector<char>& keep,
             const InsertHint& hint, int hint_vertex, InsertResult& res);
  // topology primitives
  int new_vertex(const Vec2& p);
  int new_edge(const Curve& c, const GeneratorList& g);
  void set_curve(int e, const Curve& c);
  // validate()'s checks; the local ones only on the listed vertices, edges and faces unless
  // `all` (validate_changes()).
  struct ValidationScope {
    bool all = true;
    std::vector<int> vertices, edges, faces;
  };
  std::string validate_in(const ValidationScope& scope) const;
  int new_ccb(int face, bool outer);
  int new_face(int from);
  void remove_inner(int ccb);
  void add_inner(int face, int ccb);
  int split_edge(int e, const Vec2& x);
  int insert_edge(int u, int v, const Curve& c, const GeneratorList& g, int lonely_face);
  void after_cycle_split(int old_ccb, int start_a, int start_b);
  void link(int a, int b) {
    hes_[a].next = b;
    hes_[b].prev = a;
  }
  // geometry helpers
  DirKey dir_key(int h) const;
  DirKey dir_key(const Curve& c_from_v) const;
  int compare_dirs(const Vec2& v, const DirKey& a, const DirKey& b, bool from_down) const;
  int find_pred(int v, const DirKey& d) const;
  bool cycle_is_ccw(int h) const;
  int winding(int h_start, const Vec2& p) const;
  bool point_in_face(int f, const Vec2& p, int max_halfedges) const;
  bool inside_or_on_outline(const Vec2& p) const;
  int ray_shoot_face(const Vec2& p) const;
  int locate_lonely_face(const Vec2& q, const InsertHint& hint);
  int walk_face(const Vec2& q, int start_vertex, int* steps) const;
  // grid
  void grid_build(int nx, int ny);
  void grid_add(int e);
  template <class F>
  void grid_visit(const Curve& c, double pad, F&& fn) const;
  template <class F>
  void grid_visit_box(const Box2& b, F&& fn) const;
  void grid_edges_near(const Curve& c, double pad, std::vector<int>& out) const;  // may repeat
  void edges_near(const Curve& c, double pad, std::vector<int>& out);             // each once
  void add_tag(int v, int tag);

  ReceiverFrame frame_;
  std::vector<Vec2> outline_;
  Options opt_;
  double eps_ = 0;      // snap distance
  double tan_eps_ = 0;  // snap distance for near-tangent intersection points
  Box2 box_;
  std::vector<VertexRec> verts_;
  std::vector<HalfedgeRec> hes_;
  std::vector<EdgeRec> edges_;
  std::vector<CcbRec> ccbs_;
  std::vector<FaceRec> faces_;
  Grid grid_;
  // Visit stamps of insertion (candidate edges, vertices, holes seen once per insert); queries
  // never touch them, so a const mesh is safe to share between threads.
  std::vector<int> edge_stamp_, vert_stamp_, ccb_stamp_;
  int stamp_ = 0;
  InsertHint last_hint_;
  MeshStats stats_;
  // What changed since the last validate_changes(): vertices, edges and faces from these
  // indices on are new; touched_edges_ were split (a new curve) or had generators merged in.
  int checked_vertices_ = 0, checked_edges_ = 0, checked_faces_ = 0;
  std::vector<int> touched_edges_;
};

}  // namespace penumbra
