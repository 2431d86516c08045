// Backprojections of every mesh face (paper §4, §4.1, Table 3): explicitly per face, or
// incrementally by a traversal of each receiver's mesh.
//
// Explicit (the paper's "Explicit" column): ExplicitBackprojector at the face's interior point,
// converted to the face's lists (face_backprojection.h).
//
// Incremental (§4.1): each receiver starts from one face computed explicitly (`explicit_starts`;
// faces behind the emitter's plane are known to be empty; a face one convex blocker hides the
// emitter from is empty without the exact computation, umbra_certificate.h); then a traversal crosses mesh edges
// from faces already known into their neighbours, updating the lists from the crossed edge's
// generators. When no neighbour's crossing succeeds (D0 edges out of a footprint, edges with
// several generators that cannot be ordered, a configuration no rule matches, a result that
// fails the geometric check or the shadow rays) the face is computed explicitly and counted in
// `fallbacks`. The face classes are then read from the
// lists (classify.h).
//
// The update rule (NOTES §2, derived in incremental.cpp): every event is three lines on the
// emitter plane becoming concurrent — two lines L1, L2 meeting at a "corner" c12 (an emitter
// vertex, or a projected scene vertex) and a line L3 sweeping over it — and crossing the event
// flips the small triangle the three lines bound. On the cyclic lists this is one local splice
// on the elements c12 = L1×L2, c13 = L1×L3, c23 = L2×L3. The same code serves Fig. 7 (emitter
// vertex × scene edge), Fig. 8 (emitter edge × scene vertex) and Fig. 9 (non-emitter EV,
// E_eEE, EEE). Two crossings are no triple point: the plane of a blocker face seen edge-on
// (its projection flips through a segment: the chain of the face bounding the region swaps),
// and a D0 contact line into the footprint of an object resting on the receiver (empty).
// Every result is checked by shadow rays (`boundary_seen`) before the traversal accepts it.
#pragma once
#include <string>
#include <vector>

#include "backprojection/face_backprojection.h"
#include "events/discontinuity_mesh.h"
#include "events/wedge.h"
#include "mesh/generator.h"

namespace penumbra {

class RayTracer;
class ExplicitBackprojector;

enum class BpMethod { None, Explicit, Incremental };
BpMethod parse_bp_method(const std::string& s);  // InputError on unknown names
const char* to_string(BpMethod m);

struct BackprojectionStats {
  std::string method = "none";
  double time_s = 0;
  long faces = 0;            // bounded faces given a backprojection
  long explicit_faces = 0;   // explicit computations (all faces for "explicit")
  long crossings = 0;        // faces obtained by an incremental update
  long multi_generator = 0;  // ... of those, across an edge with several generators
  long seeded = 0;           // faces behind the emitter's plane (empty, no computation)
  long explicit_starts = 0;  // explicit start faces (one per receiver, or part beyond the emitter plane)
  long fallbacks = 0;        // faces computed explicitly because no crossing succeeded
  long fallback_d0 = 0, fallback_no_rule = 0, fallback_check = 0, fallback_multi = 0;  // last reason seen
  long probe_rejections = 0;  // crossings refused by shadow rays (each crossing is tried once)
  // Starts and fallbacks certified umbra by one blocker (umbra_certificate.h) instead of an
  // explicit computation (counted in explicit_starts / fallbacks, not in explicit_faces).
  long umbra_certified = 0;
  long distinct = 0;  // entries of the shared store
  long stored_elements = 0;
  // The classes read from the lists (classify.h) and that stage's time (included in time_s).
  long faces_light = 0, faces_penumbra = 0, faces_umbra = 0, penumbral_groups = 0;
  double time_classify_s = 0;
};

// The backprojections of every face of a DiscontinuityMesh: the shared store the faces'
// `backprojection` slots index into.
struct MeshBackprojections {
  BpMethod method = BpMethod::None;
  BackprojectionStore store;
  // The face's lists, or null when the face has none (method None, unbounded face).
  const FaceBackprojection* of(const ReceiverMesh& m, FaceHandle f) const {
    const int i = m.backprojection(f);
    return i >= 0 && i < store.size() ? &store.at(i) : nullptr;
  }
};

// Fills every bounded face's backprojection slot of `dm` (the meshes are owned by `dm`; the
// slots index the returned store). The classes are the next stage (classify.h, which also has
// compute_backprojections: both stages). threads: 0 all cores.
MeshBackprojections backproject_faces(DiscontinuityMesh& dm, const RayTracer& tracer, BpMethod method, int threads,
                                      BackprojectionStats* stats);

// The segment from `from` to `target` meets no polygon of `scene` at a point strictly inside both,
// decided in double precision for every polygon that may meet it (`tol`: absolute, how near a
// plane an end may lie and not cross it). Exposed for the tests.
bool segment_clear(const Scene& scene, const RayTracer& tracer, const Vec3& from, const Vec3& target, double tol);

// One crossing (exposed for the tests): the lists of the face on the other side of an edge with
// generators `gens`, from the lists `from` of a face with interior point q_from; q_to a point of
// the target face. Returns false (with a reason) when no rule applies or the result fails the
// geometric check at q_to.
class IncrementalUpdater {
 public:
  // With a tracer, a corner triangle that would appear from nothing (P2') is kept only where a
  // shadow ray sees it; without one it always appears.
  IncrementalUpdater(const Scene& scene, const SceneAdjacency& adj, const RayTracer* tracer = nullptr);
  enum class Result { Ok, D0, NoRule, Check, Multi };
  // receiver_normal: the receiver's plane normal (both points lie in that plane); without it the
  // events on the receiver's own horizon (events/receiver_horizon.h) are not recognized.
  Result cross(const FaceBackprojection& from, const GeneratorList& gens, const Vec3& q_from, const Vec3& q_to,
               FaceBackprojection& out, std::string* rule = nullptr, const Vec3* receiver_normal = nullptr) const;
  // Geometric sanity of lists at a point: loops of >= 3 elements whose consecutive elements
  // share exactly one line, positions on the emitter, no two edges crossing, area within the
  // emitter's. "" when it holds.
  std::string check(const FaceBackprojection& bp, const Vec3& q) const;
  // Shadow rays from `origin` (q lifted off its receiver) on both sides of every edge of the
  // lists at q (a point just inside the region beside the edge's midpoint must see the emitter,
  // a point just outside must not) and to probe points spread over the emitter (seen exactly
  // where the lists claim). A crossing whose edge's generators miss an event leaves some edge
  // off its place or a piece unclaimed, which these rays see. With `old` (the lists the crossing
  // started from), an edge too short for any ray to probe fails unless `old` has it too. True
  // without a tracer.
  // q lies in the footprint, on the receiver, of the object resting there along the D0 contact
  // line `d0` (the polygon of the object in the receiver's plane, or the cycle of an open object's
  // bottom edges there): the object hides the whole emitter from q, so its lists are empty.
  bool in_footprint(const Generator& d0, const Vec3& q) const;
  bool boundary_seen(const FaceBackprojection& bp, const Vec3& q, const Vec3& origin, BpScratch& scratch,
                     const FaceBackprojection* old = nullptr) const;

 private:
  // q lies in polygon p's plane and strictly inside it (an object resting on the receiver).
  bool in_resting_polygon(PolygonId p, const Vec3& q) const;
  const Scene& scene_;
  const SceneAdjacency& adj_;
  const RayTracer* tracer_;
  BackprojectionEvaluator eval_;
  double tol_;                             // 1e-9 of the scene size
  double contact_tol_;                     // the meshing's contact tolerance (events/contacts.h) of the scene size
  std::vector<std::vector<Vec3>> probes_;  // per emitter, points strictly inside it
  // Per scene vertex, the edges of other objects whose interior holds it (T-contacts,
  // events/contacts.h): seen from any point, v' lies on their projections.
  std::vector<std::vector<EdgeId>> resting_;
  // Per scene edge, the smallest edge of its collinear chain (-1 alone): edges of one object
  // joined end to end at straight vertices, between polygons of the same planes (a subdivided
  // face's side). They are one line on the emitter plane from every point. Per chain's smallest
  // edge, its edges.
  std::vector<int> chain_;
  std::vector<std::vector<int>> chain_members_;
};

}  // namespace penumbra
