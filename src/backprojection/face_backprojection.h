// The backprojection of a mesh face (paper §4, §5.1): the ordered cyclic lists of bp-elements
// (§2) whose projection through any point P of the face is the visible part of the emitter.
//
//  * FaceBackprojection: one face's lists, flat. Loop k is elements[loop_begin(k), loop_end[k]).
//    Outer loops run counter-clockwise about the emitter normal, holes clockwise (evaluated at
//    any point of the face), so no polygon/hole grouping is stored: Eq. 1 is linear in the
//    region and a clockwise loop subtracts. Light faces hold the whole emitter (V0 .. Vn-1),
//    umbra faces no loop. Stored canonically (each loop rotated to its smallest element, loops
//    sorted), so equal backprojections are equal vectors.
//  * BackprojectionStore: the interned table of distinct backprojections; a face's
//    `ReceiverMesh::backprojection` slot is an index into it, so faces with the same lists (all
//    light faces of an emitter, all umbra faces, neighbours across D0 lines) share storage.
//    It lives next to the DiscontinuityMesh (incremental.h builds both).
//  * BackprojectionEvaluator: the instance at P (§2 "Computing the backprojection instance").
//    Every scene line is a plane: a scene edge (a, b) the plane through P, a and b; a plane
//    trace (bp_element.h) its polygon's plane. A type 2 element is that plane ∩ the emitter
//    edge's line, a type 3 element the two planes ∩ the emitter plane (Cramer's rule), a type 1
//    the emitter vertex. Then Eq. 1 with horizon clipping (geometry/irradiance.h), written here
//    over a caller-owned scratch so the per-pixel path allocates nothing once warm.
#pragma once
#include <string>
#include <unordered_map>
#include <vector>

#include "backprojection/bp_element.h"
#include "backprojection/instance.h"
#include "geometry/vec.h"
#include "scene/scene.h"

namespace penumbra {

struct FaceBackprojection {
  EmitterId emitter = -1;
  std::vector<BpElement> elements;  // all loops, concatenated
  std::vector<int> loop_end;        // end offset of each loop in `elements`

  int loops() const { return int(loop_end.size()); }
  int loop_begin(int k) const { return k ? loop_end[k - 1] : 0; }
  bool empty() const { return loop_end.empty(); }
  void add_loop(const std::vector<BpElement>& loop);
  // Rotates each loop to its smallest rotation and sorts the loops (the canonical form).
  void canonicalize();
  bool operator==(const FaceBackprojection& o) const {
    return emitter == o.emitter && elements == o.elements && loop_end == o.loop_end;
  }
  // "(V0 V1 V2) (e3|e4 E1|e3 E1|e4)": the canonical lists as text.
  std::string text() const;
};

// The lists of an explicit instance (its outer loops and holes, each as one loop).
FaceBackprojection lists_of(const BackprojectionInstance& instance);
// The lists of the whole emitter (light faces) and of nothing (umbra faces).
FaceBackprojection full_lists(EmitterId id, const Emitter& emitter);
FaceBackprojection empty_lists(EmitterId id);

class BackprojectionStore {
 public:
  // Index of `bp` (canonicalized first), adding it when new.
  int intern(FaceBackprojection bp);
  const FaceBackprojection& at(int index) const { return table_[index]; }
  int size() const { return int(table_.size()); }
  // Tests only: overwrite one entry in place (e.g. plant an error for the verifier).
  void overwrite(int index, FaceBackprojection bp) { table_[index] = std::move(bp); }
  long stored_elements() const;

 private:
  // FNV-1a over the key's ints (the index holds ~1 key per face: a tree of vector keys made
  // interning, which runs serially after the parallel backprojections, a few % of their time).
  struct KeyHash {
    size_t operator()(const std::vector<int>& key) const {
      uint64_t h = 0xcbf29ce484222325ULL;
      for (int x : key) h = (h ^ uint32_t(x)) * 0x100000001b3ULL;
      return size_t(h);
    }
  };
  std::vector<FaceBackprojection> table_;
  std::unordered_map<std::vector<int>, int, KeyHash> index_;
};

// Per-thread scratch of the evaluator (reused: no allocation once its buffers have grown).
struct BpScratch {
  std::vector<Vec3> pos;   // element positions at P
  std::vector<Vec3> clip;  // one horizon-clipped loop
  // Eq. 1 at up to four points at once (eq1_terms.h): the element positions of each point, and
  // a clipped loop's, by coordinate and lane.
  std::vector<double> lanes, clip_lanes;
};

class BackprojectionEvaluator {
 public:
  explicit BackprojectionEvaluator(const Scene& scene);

  // Position on the emitter plane of element `e` of emitter `k` seen from P. `ok` false when
  // undefined (planes parallel to the emitter line / plane).
  Vec3 position(EmitterId k, const BpElement& e, const Vec3& P, bool* ok = nullptr) const;
  // Positions of all elements of bp into scratch.pos.
  void positions(const FaceBackprojection& bp, const Vec3& P, BpScratch& scratch) const;
  // Eq. 1 factor F (irradiance / radiance) of the instance at P with receiver normal n.
  double factor(const FaceBackprojection& bp, const Vec3& P, const Vec3& n, BpScratch& scratch) const;
  RGB irradiance(const FaceBackprojection& bp, const Vec3& P, const Vec3& n, BpScratch& scratch) const;
  // The instance at P as polygons with holes (a hole goes to the smallest outer loop containing
  // it), canonicalized: what the verifier compares with the explicit instance's signature.
  BackprojectionInstance instance(const FaceBackprojection& bp, const Vec3& P) const;

  // Signed area of loop k at the positions in scratch.pos, about the emitter normal.
  double loop_area(EmitterId k, const FaceBackprojection& bp, int loop, const BpScratch& scratch) const;

  const Scene& scene() const { return scene_; }

 private:
  // Plane of a scene line seen from P: n.x = d.
  bool line_plane(int line, const Vec3& P, Vec3& n, double& d) const;
  const Scene& scene_;
};

}  // namespace penumbra
