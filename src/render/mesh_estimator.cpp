#include "render/mesh_estimator.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "backprojection/classify.h"
#include "backprojection/eq1_terms.h"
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

// The cell grid of one receiver (MeshFaceIndex::Receiver): about 64 cells per edge, at most
// 4096 (and 128 a side: building it is part of every frame). Cells within twice the snap tolerance of an edge's box
// (segments in pieces no longer than a cell, so a diagonal edge does not claim its whole box; arcs by their box,
// padded) are touched; each 4-connected group of untouched cells lies in one face, located once at a cell centre.
void build_cell_grid(const ReceiverMesh& m, MeshFaceIndex::Receiver& r, LocateScratch& scratch) {
  Box2 box;
  for (const Vec2& q : m.outline()) box.extend(q);
  const Vec2 ext = box.hi - box.lo;
  if (!(ext.x() > 0 && ext.y() > 0) || m.num_edges() == 0) return;
  const double want = std::clamp(64.0 * m.num_edges(), 64.0, 4096.0);
  const double side = std::sqrt(ext.x() * ext.y() / want);
  r.nx = std::clamp(int(std::ceil(ext.x() / side)), 1, 128);
  r.ny = std::clamp(int(std::ceil(ext.y() / side)), 1, 128);
  r.origin = box.lo;
  r.inv_cell = Vec2(r.nx / ext.x(), r.ny / ext.y());
  const int kTouched = -2, kUnknown = -3, kInGroup = -4;
  r.cells.assign(size_t(r.nx) * size_t(r.ny), kUnknown);
  const double pad = 2 * m.snap_tolerance() + 1e-12 * box.diagonal();
  const auto mark = [&](const Box2& b) {
    const int i0 = std::max(0, r.cell_x(b.lo.x())), i1 = std::min(r.nx - 1, r.cell_x(b.hi.x()));
    const int j0 = std::max(0, r.cell_y(b.lo.y())), j1 = std::min(r.ny - 1, r.cell_y(b.hi.y()));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) r.cells[size_t(j) * size_t(r.nx) + size_t(i)] = kTouched;
  };
  const double piece = std::min(ext.x() / r.nx, ext.y() / r.ny);
  for (int e = 0; e < m.num_edges(); ++e) {
    const Curve& c = m.curve(EdgeHandle(e));
    if (!c.is_segment()) {
      const Box2 b = c.bbox();
      mark(b.inflated(pad + 1e-2 * b.diagonal()));
      continue;
    }
    const Vec2 a = c.source(), d = c.target() - c.source();
    const int n = std::clamp(int(std::ceil(d.norm() / piece)), 1, 4 * (r.nx + r.ny));
    Vec2 p0 = a;
    for (int k = 1; k <= n; ++k) {
      const Vec2 p1 = k == n ? c.target() : Vec2(a + (double(k) / n) * d);
      Box2 b;
      b.extend(p0), b.extend(p1);
      mark(b.inflated(pad));
      p0 = p1;
    }
  }
  std::vector<int> group;
  for (int j0 = 0; j0 < r.ny; ++j0)
    for (int i0 = 0; i0 < r.nx; ++i0) {
      if (r.cells[size_t(j0) * size_t(r.nx) + size_t(i0)] != kUnknown) continue;
      group.assign(1, j0 * r.nx + i0);
      r.cells[size_t(group[0])] = kInGroup;  // in this group
      for (size_t g = 0; g < group.size(); ++g) {
        const int i = group[g] % r.nx, j = group[g] / r.nx;
        const int nb[4][2] = {{i - 1, j}, {i + 1, j}, {i, j - 1}, {i, j + 1}};
        for (const auto& q : nb)
          if (q[0] >= 0 && q[1] >= 0 && q[0] < r.nx && q[1] < r.ny &&
              r.cells[size_t(q[1]) * size_t(r.nx) + size_t(q[0])] == kUnknown) {
            r.cells[size_t(q[1]) * size_t(r.nx) + size_t(q[0])] = kInGroup;
            group.push_back(q[1] * r.nx + q[0]);
          }
      }
      // The face of the group: located at the centre of its first cell (which maps to that cell
      // and is farther than the snap tolerance from every edge, so locate finds a face).
      int face = -1;
      const Vec2 centre(r.origin.x() + (i0 + 0.5) / r.inv_cell.x(), r.origin.y() + (j0 + 0.5) / r.inv_cell.y());
      if (r.cell_x(centre.x()) == i0 && r.cell_y(centre.y()) == j0) {
        const LocateResult lr = m.locate(centre, FaceHandle(), scratch);
        if (lr.kind == LocateResult::Kind::Face && lr.face && lr.face != m.unbounded_face()) face = lr.face.i;
      }
      for (int c : group) r.cells[size_t(c)] = face;
    }
  for (int& c : r.cells)
    if (c == kTouched) c = -1;
}

}  // namespace

MeshFaceIndex::MeshFaceIndex(const DiscontinuityMesh& dm, int threads) {
  receivers_.resize(dm.receivers().size());
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(size_t(0), receivers_.size(), [&](size_t ri) {
      const ReceiverMesh& m = *dm.receivers()[ri].mesh;
      Receiver& r = receivers_[ri];
      Box2 ob;
      for (const Vec2& q : m.outline()) r.centroid += q / double(m.outline().size()), ob.extend(q);
      r.size = ob.diagonal();
      r.faces.resize(size_t(m.num_faces()));
      for (int f = 1; f < m.num_faces(); ++f) {
        FaceGeom& g = r.faces[size_t(f)];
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
      LocateScratch scratch;
      build_cell_grid(m, r, scratch);
    });
  });
}

namespace {

class MeshEstimator final : public IrradianceEstimator {
 public:
  MeshEstimator(const Scene& scene, const std::vector<MeshLayer>& layers, int threads)
      : scene_(scene), layers_(layers), eval_(scene) {
    const size_t ne = scene.emitters.size();
    layer_of_.assign(ne, -1);
    offset_.assign(ne, 0);
    // Each emitter's records: the layer holding them, and the offset that numbers them as one
    // mesh of all emitters (ordered by emitter, then polygon) would.
    std::vector<long> first(ne * layers_.size(), -1), count(ne * layers_.size(), 0);
    for (size_t l = 0; l < layers_.size(); ++l) {
      const auto& recs = layers_[l].dm->receivers();
      for (size_t ri = 0; ri < recs.size(); ++ri) {
        const size_t k = size_t(recs[ri].emitter);
        if (first[k * layers_.size() + l] < 0) first[k * layers_.size() + l] = long(ri);
        ++count[k * layers_.size() + l];
      }
    }
    long before = 0;
    for (size_t k = 0; k < ne; ++k)
      for (size_t l = 0; l < layers_.size(); ++l) {
        if (!count[k * layers_.size() + l]) continue;
        if (layer_of_[k] >= 0) throw std::invalid_argument("make_mesh_estimator: an emitter in two layers");
        layer_of_[k] = int(l);
        offset_[k] = before - first[k * layers_.size() + l];
        before += count[k * layers_.size() + l];
      }
    records_ = size_t(before);
    for (MeshLayer& l : layers_)
      if (!l.faces) {
        owned_.push_back(std::make_unique<MeshFaceIndex>(*l.dm, threads));
        l.faces = owned_.back().get();
      }
  }
  std::string name() const override { return "mesh"; }
  bool exact() const override { return true; }
  Estimate estimate(const ShadingPoint& x, Pcg32&, EstimatorCounters& counters) const override {
    SampleEstimate s;
    estimate_points({&x, 1}, {&s, 1}, counters);
    return s.estimate;
  }
  // Region: the face found on each emitter's receiver mesh (paper §5.1: irradiance is smooth
  // inside a face of the discontinuity mesh).
  SampleEstimate estimate_sample(const ShadingPoint& x, const PixelSample&, Pcg32&,
                                 EstimatorCounters& counters) const override {
    SampleEstimate s;
    estimate_points({&x, 1}, {&s, 1}, counters);
    return s;
  }
  // Per emitter, in order: each point's face on its receiver's mesh, then Eq. 1 over the
  // face's stored lists, at up to four consecutive points of one backprojection at once
  // (eq1_terms.h; a point's value does not depend on the others).
  void estimate_points(std::span<const ShadingPoint> points, std::span<SampleEstimate> out,
                       EstimatorCounters& counters) const override {
    Local& l = local_.local();
    if (l.hint.empty()) l.hint.assign(records_, -1);
    l.polygon.resize(points.size());
    for (size_t i = 0; i < points.size(); ++i) {
      ++counters.points;
      out[i] = {Estimate{}, 0x9e3779b97f4a7c15ULL};  // the region hash's seed (shade_with_region)
      l.polygon[i] = points[i].polygon >= 0 ? points[i].polygon : polygon_of(points[i]);
    }
    for (EmitterId k = 0; k < EmitterId(scene_.emitters.size()); ++k) {
      if (layer_of_[size_t(k)] < 0) continue;
      const MeshLayer& layer = layers_[size_t(layer_of_[size_t(k)])];
      const Emitter& e = scene_.emitters[k];
      // The points waiting for Eq. 1 over one backprojection.
      const FaceBackprojection* bp = nullptr;
      int count = 0;
      size_t idx[4];
      Vec3 P[4], n[4];
      const auto flush = [&] {
        double F[4];
        if (count) eq1_factors(eval_, *bp, P, n, count, F, l.scratch);
        for (int j = 0; j < count; ++j) out[idx[j]].estimate.value += e.radiance * F[j];
        count = 0;
      };
      for (size_t i = 0; i < points.size(); ++i) {
        const ShadingPoint& x = points[i];
        if (l.polygon[i] < 0) continue;
        const ReceiverRecord* rec = layer.dm->find(l.polygon[i], k);
        if (!rec) continue;
        if (e.normal.dot(x.p) <= e.offset) continue;
        const ReceiverMesh& m = *rec->mesh;
        const size_t ri = size_t(rec - layer.dm->receivers().data());
        const size_t gi = size_t(long(ri) + offset_[size_t(k)]);  // as in one mesh of all emitters
        int& hint = l.hint[gi];
        const FaceHandle f = find_face(layer.faces->receiver(ri), m, m.frame().to_2d(x.p), hint, l.locate);
        if (!f || f == m.unbounded_face()) continue;
        hint = f.i;
        uint64_t& region = out[i].region;
        region = (region ^ (uint64_t(gi) << 32 | uint32_t(f.i))) * 0x100000001b3ULL;
        const FaceBackprojection* fb = layer.bps->of(m, f);
        if (!fb || fb->empty()) continue;  // umbra: nothing
        if (fb != bp || count == 4) flush(), bp = fb;
        idx[count] = i, P[count] = x.p, n[count] = x.n, ++count;
      }
      flush();
    }
    for (size_t i = 0; i < points.size(); ++i)
      if (out[i].region == kNoRegion) --out[i].region;
  }

 private:
  static bool inside(const MeshFaceIndex::FaceGeom& g, const Vec2& q) {
    if (!g.straight || q.x() < g.box.lo.x() || q.x() > g.box.hi.x() || q.y() < g.box.lo.y() || q.y() > g.box.hi.y())
      return false;
    return point_in_loops(g.loops, q) == PolygonSide::Inside;  // on the boundary: ask locate
  }
  // The face of a receiver containing p: the face of p's grid cell when no edge touches it,
  // else the hint face or one of its neighbours when a crossing-number test on their (straight)
  // boundaries says so — the common case for neighbouring pixels — else ReceiverMesh::locate
  // with this thread's scratch (it only reads the mesh: threads share the meshes without a
  // lock). Every path gives the grid's face where the grid has one (MeshFaceIndex).
  static FaceHandle find_face(const MeshFaceIndex::Receiver& r, const ReceiverMesh& m, const Vec2& p, int hint,
                              LocateScratch& scratch) {
    if (!r.cells.empty()) {
      const int g = r.face_at(p);
      if (g > 0) return FaceHandle(g);
    }
    const auto& fs = r.faces;
    if (hint > 0) {
      if (inside(fs[size_t(hint)], p)) return FaceHandle(hint);
      for (int nb : fs[size_t(hint)].neighbours)
        if (inside(fs[size_t(nb)], p)) return FaceHandle(nb);
    }
    FaceHandle f = locate_face(m, p, FaceHandle(hint), scratch);
    if (!f || f == m.unbounded_face()) {
      // A hit point a rounding error outside the receiver's outline (on the seam between two
      // polygons): pull it towards the outline's centroid by 1e-7 of the outline's size.
      const Vec2 q = p + 1e-7 * (r.centroid - p).normalized() * r.size;
      f = locate_face(m, q, FaceHandle(hint), scratch);
      if ((!f || f == m.unbounded_face()) && hint > 0) f = FaceHandle(hint);
    }
    return f;
  }
  // A free point (`penumbra irradiance`): the receiver polygon it lies on (plane within 1e-7 of
  // the scene size, inside the outline, receiving side facing n), or -1; records in the order of
  // one mesh of all emitters.
  PolygonId polygon_of(const ShadingPoint& x) const {
    const double tol = 1e-7 * scene_.bounds().extent();
    for (EmitterId k = 0; k < EmitterId(scene_.emitters.size()); ++k) {
      if (layer_of_[size_t(k)] < 0) continue;
      for (const ReceiverRecord& r : layers_[size_t(layer_of_[size_t(k)])].dm->receivers()) {
        if (r.emitter != k) continue;
        const ReceiverMesh& m = *r.mesh;
        if (std::abs(m.frame().height(x.p)) > tol || r.normal.dot(x.n) <= 0) continue;
        const FaceHandle f = locate_face(m, m.frame().to_2d(x.p), FaceHandle(), local_.local().locate);
        if (f && f != m.unbounded_face()) return r.polygon;
      }
    }
    return -1;
  }
  struct Local {
    std::vector<int> hint;           // per receiver record (numbered as one mesh): the last face found
    std::vector<PolygonId> polygon;  // per point of estimate_points: its receiver polygon
    BpScratch scratch;
    LocateScratch locate;
  };
  const Scene& scene_;
  std::vector<MeshLayer> layers_;
  std::vector<std::unique_ptr<MeshFaceIndex>> owned_;  // the face indexes the layers did not bring
  std::vector<int> layer_of_;                          // per emitter: the layer holding its records, -1 none
  std::vector<long> offset_;                           // per emitter: layer record index -> one-mesh index
  size_t records_ = 0;
  BackprojectionEvaluator eval_;
  // A key per instance: local() is a native thread-local lookup, not a hash of the thread id.
  mutable tbb::enumerable_thread_specific<Local, tbb::cache_aligned_allocator<Local>, tbb::ets_key_per_instance> local_;
};

}  // namespace

void MeshForRendering::compute(const Scene& scene, const RayTracer& tracer, BpMethod method, int threads,
                               const MeshingSceneIndex* index, const std::vector<EmitterId>& emitters) {
  const auto t0 = std::chrono::steady_clock::now();
  MeshingOptions mo;
  mo.threads = threads;
  mo.emitters = emitters;
  dm = index ? build_discontinuity_mesh(scene, *index, mo, &mesh_stats)
             : build_discontinuity_mesh(scene, mo, &mesh_stats);
  mesh_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  bps = compute_backprojections(dm, tracer, method, threads, &bp_stats);
  const auto t1 = std::chrono::steady_clock::now();
  faces = MeshFaceIndex(dm, threads);
  faces_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
}

std::unique_ptr<IrradianceEstimator> MeshForRendering::build(const Scene& scene, const RayTracer& tracer,
                                                             BpMethod method, int threads,
                                                             const MeshingSceneIndex* index) {
  compute(scene, tracer, method, threads, index);
  return make_mesh_estimator(scene, {layer()}, threads);
}

std::unique_ptr<IrradianceEstimator> make_mesh_estimator(const Scene& scene, const DiscontinuityMesh& dm,
                                                         const MeshBackprojections& bps) {
  return make_mesh_estimator(scene, {MeshLayer{&dm, &bps, nullptr}});
}

std::unique_ptr<IrradianceEstimator> make_mesh_estimator(const Scene& scene, const std::vector<MeshLayer>& layers,
                                                         int threads) {
  return std::make_unique<MeshEstimator>(scene, layers, threads);
}

}  // namespace penumbra
