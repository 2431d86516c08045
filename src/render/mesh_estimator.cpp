#include "render/mesh_estimator.h"

#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "backprojection/classify.h"
#include "geometry/predicates.h"

namespace penumbra {

FaceHandle locate_face(const ReceiverMesh& m, const Vec2& p, FaceHandle hint, LocateScratch& scratch) {
  const LocateResult r = m.locate(p, hint, scratch);
  FaceHandle f;
  switch (r.kind) {
    case LocateResult::Kind::Face:
      f = r.face;
      break;
    case LocateResult::Kind::Edge:
      f = m.face(r.halfedge);
      if (f == m.unbounded_face()) f = m.neighbour(r.halfedge);
      break;
    case LocateResult::Kind::Vertex: {
      const HalfedgeHandle h0 = m.out_halfedge(r.vertex);
      if (!h0) return FaceHandle();
      f = m.face(h0);
      if (f == m.unbounded_face()) f = m.neighbour(h0);
      break;
    }
  }
  return f;
}

namespace {

class MeshEstimator final : public IrradianceEstimator {
 public:
  MeshEstimator(const Scene& scene, const DiscontinuityMesh& dm, const MeshBackprojections& bps)
      : scene_(scene), dm_(dm), bps_(bps), eval_(scene) {
    // Per face of every mesh: its boundary as polygons (exact for straight edges) and its
    // neighbours, for the thread-safe walk below.
    faces_.resize(dm.receivers().size());
    centroid_.resize(dm.receivers().size(), Vec2::Zero());
    size_.resize(dm.receivers().size(), 0.0);
    for (size_t ri = 0; ri < dm.receivers().size(); ++ri) {
      const ReceiverMesh& m = *dm.receivers()[ri].mesh;
      auto& fs = faces_[ri];
      Box2 ob;
      for (const Vec2& q : m.outline()) centroid_[ri] += q / double(m.outline().size()), ob.extend(q);
      size_[ri] = ob.diagonal();
      fs.resize(m.num_faces());
      for (int f = 1; f < m.num_faces(); ++f) {
        FaceGeom& g = fs[f];
        for (HalfedgeHandle h : m.boundary_halfedges(FaceHandle(f))) {
          if (!m.curve(m.edge(h)).is_segment()) g.straight = false;
          const int nb = m.neighbour(h).i;
          if (nb > 0 && std::find(g.neighbours.begin(), g.neighbours.end(), nb) == g.neighbours.end())
            g.neighbours.push_back(nb);
        }
        g.loops = m.boundary_polylines(FaceHandle(f), 1);
        for (const auto& l : g.loops)
          for (const Vec2& q : l) g.box.extend(q);
      }
    }
  }
  std::string name() const override { return "mesh"; }
  bool exact() const override { return true; }
  Estimate estimate(const ShadingPoint& x, Pcg32&, EstimatorCounters& counters) const override {
    return shade(x, counters, nullptr);
  }
  // Region: the face found on each emitter's receiver mesh (paper §5.1: irradiance is smooth
  // inside a face of the discontinuity mesh).
  SampleEstimate estimate_sample(const ShadingPoint& x, const PixelSample&, Pcg32&,
                                 EstimatorCounters& counters) const override {
    return shade_with_region([&](uint64_t* region) { return shade(x, counters, region); });
  }

 private:
  Estimate shade(const ShadingPoint& x, EstimatorCounters& counters, uint64_t* region) const {
    Estimate est;
    ++counters.points;
    Local& l = local_.local();
    const PolygonId polygon = x.polygon >= 0 ? x.polygon : polygon_of(x);
    if (polygon < 0) return est;
    if (l.hint.empty()) l.hint.assign(dm_.receivers().size(), -1);
    for (EmitterId k = 0; k < EmitterId(scene_.emitters.size()); ++k) {
      const ReceiverRecord* rec = dm_.find(polygon, k);
      if (!rec) continue;
      const Emitter& e = scene_.emitters[k];
      if (e.normal.dot(x.p) <= e.offset) continue;
      const ReceiverMesh& m = *rec->mesh;
      const size_t ri = size_t(rec - dm_.receivers().data());
      int& hint = l.hint[ri];
      const FaceHandle f = find_face(ri, m, m.frame().to_2d(x.p), hint, l.locate);
      if (!f || f == m.unbounded_face()) continue;
      hint = f.i;
      if (region) *region = (*region ^ (uint64_t(ri) << 32 | uint32_t(f.i))) * 0x100000001b3ULL;
      const FaceBackprojection* bp = bps_.of(m, f);
      if (!bp) continue;
      est.value += eval_.irradiance(*bp, x.p, x.n, l.scratch);
    }
    return est;
  }

  struct FaceGeom {
    std::vector<std::vector<Vec2>> loops;
    Box2 box;
    std::vector<int> neighbours;
    bool straight = true;
  };
  bool inside(const FaceGeom& g, const Vec2& q) const {
    if (!g.straight || q.x() < g.box.lo.x() || q.x() > g.box.hi.x() || q.y() < g.box.lo.y() || q.y() > g.box.hi.y())
      return false;
    return point_in_loops(g.loops, q) == PolygonSide::Inside;  // on the boundary: ask locate
  }
  // The face of record ri containing p: the hint face or one of its neighbours when a
  // crossing-number test on their (straight) boundaries says so — the common case for
  // neighbouring pixels — else ReceiverMesh::locate with this thread's scratch (it only reads
  // the mesh: threads share the meshes without a lock).
  FaceHandle find_face(size_t ri, const ReceiverMesh& m, const Vec2& p, int hint, LocateScratch& scratch) const {
    const auto& fs = faces_[ri];
    if (hint > 0) {
      if (inside(fs[hint], p)) return FaceHandle(hint);
      for (int nb : fs[hint].neighbours)
        if (inside(fs[nb], p)) return FaceHandle(nb);
    }
    FaceHandle f = locate_face(m, p, FaceHandle(hint), scratch);
    if (!f || f == m.unbounded_face()) {
      // A hit point a rounding error outside the receiver's outline (on the seam between two
      // polygons): pull it towards the outline's centroid by 1e-7 of the outline's size.
      const Vec2 q = p + 1e-7 * (centroid_[ri] - p).normalized() * size_[ri];
      f = locate_face(m, q, FaceHandle(hint), scratch);
      if ((!f || f == m.unbounded_face()) && hint > 0) f = FaceHandle(hint);
    }
    return f;
  }
  // A free point (`penumbra irradiance`): the receiver polygon it lies on (plane within 1e-7 of
  // the scene size, inside the outline, receiving side facing n), or -1.
  PolygonId polygon_of(const ShadingPoint& x) const {
    const double tol = 1e-7 * scene_.bounds().extent();
    for (const ReceiverRecord& r : dm_.receivers()) {
      const ReceiverMesh& m = *r.mesh;
      if (std::abs(m.frame().height(x.p)) > tol || r.normal.dot(x.n) <= 0) continue;
      const FaceHandle f = locate_face(m, m.frame().to_2d(x.p), FaceHandle(), local_.local().locate);
      if (f && f != m.unbounded_face()) return r.polygon;
    }
    return -1;
  }
  struct Local {
    std::vector<int> hint;  // per receiver record: the last face found
    BpScratch scratch;
    LocateScratch locate;
  };
  const Scene& scene_;
  const DiscontinuityMesh& dm_;
  const MeshBackprojections& bps_;
  BackprojectionEvaluator eval_;
  mutable tbb::enumerable_thread_specific<Local> local_;
  std::vector<std::vector<FaceGeom>> faces_;  // per record, per face
  std::vector<Vec2> centroid_;                // per record: of the outline's vertices
  std::vector<double> size_;                  // per record: the outline's box diagonal
};

}  // namespace

std::unique_ptr<IrradianceEstimator> MeshForRendering::build(const Scene& scene, const RayTracer& tracer,
                                                             BpMethod method, int threads,
                                                             const MeshingSceneIndex* index) {
  const auto t0 = std::chrono::steady_clock::now();
  MeshingOptions mo;
  mo.threads = threads;
  dm = index ? build_discontinuity_mesh(scene, *index, mo, &mesh_stats)
             : build_discontinuity_mesh(scene, mo, &mesh_stats);
  mesh_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  bps = compute_backprojections(dm, tracer, method, threads, &bp_stats);
  return make_mesh_estimator(scene, dm, bps);
}

std::unique_ptr<IrradianceEstimator> make_mesh_estimator(const Scene& scene, const DiscontinuityMesh& dm,
                                                         const MeshBackprojections& bps) {
  return std::make_unique<MeshEstimator>(scene, dm, bps);
}

}  // namespace penumbra
