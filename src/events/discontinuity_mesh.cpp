#include "events/discontinuity_mesh.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <deque>

#include "events/contacts.h"
#include "events/nonemitter_ev.h"
#include "scene/builder.h"
#include "events/voxel_grid.h"
#include "events/wedge_cast.h"
#include "util/progress.h"

namespace penumbra {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct EmitterContext {
  EmitterId k;
  std::vector<Wedge> wedges;
  std::vector<std::vector<EventSegment>> events;  // per wedge
  CastCounters cast;
  WedgeCounts counts;
  NonEmitterEvCounts nonemitter{};
  size_t first_nonemitter = 0;  // wedges from here on are non-emitter EV
  double t_nonemitter = 0, t_nonemitter_cast = 0;
  double t_wedges = 0, t_cast = 0, t_insert = 0;
  long insertions = 0, faces_crossed = 0;
};

}  // namespace

const ReceiverRecord* DiscontinuityMesh::find(PolygonId polygon, EmitterId emitter) const {
  const size_t n = scene_->polygons.size();
  const size_t i = size_t(emitter) * n + size_t(polygon);
  if (emitter < 0 || polygon < 0 || i >= index_.size() || index_[i] < 0) return nullptr;
  return &receivers_[index_[i]];
}

bool receives_from(const Scene& scene, PolygonId pid, EmitterId k, double tol, Vec3* receiving_normal) {
  const Polygon& p = scene.polygons[pid];
  const Emitter& em = scene.emitters[k];
  double pmax = -INFINITY;  // how far the polygon reaches in front of the emitter
  for (VertexId v : p.vertices) pmax = std::max(pmax, em.normal.dot(scene.vertices[v]) - em.offset);
  if (pmax <= tol) return false;
  double emax = -INFINITY, emin = INFINITY;  // the emitter relative to the polygon's plane
  for (const Vec3& s : em.vertices) {
    const double h = p.normal.dot(s) - p.offset;
    emax = std::max(emax, h), emin = std::min(emin, h);
  }
  const bool front = emax > tol, back = emin < -tol && scene.receives_on_back(pid);
  if (!front && !back) return false;
  if (receiving_normal) {
    // Two-sided and straddled by the emitter: the side facing most of it.
    *receiving_normal = (front && (!back || emax >= -emin)) ? p.normal : Vec3(-p.normal);
  }
  return true;
}

DiscontinuityMesh build_discontinuity_mesh(const Scene& scene, const MeshingOptions& opt, MeshingStats* stats) {
  const auto t_start = Clock::now();
  MeshingStats st;
  st.n = long(scene.polygons.size());
  st.e = long(scene.edges.size());
  st.emitters = long(scene.emitters.size());
  st.grid = opt.use_grid;
  const double scale = std::max(1e-300, scene.bounds().extent());
  const size_t n = scene.polygons.size();

  DiscontinuityMesh dm;
  dm.scene_ = &scene;
  dm.index_.assign(n * scene.emitters.size(), -1);
  for (EmitterId k = 0; k < EmitterId(scene.emitters.size()); ++k)
    for (PolygonId p = 0; p < PolygonId(n); ++p) {
      Vec3 normal;
      if (!receives_from(scene, p, k, 1e-9 * scale, &normal)) continue;
      const Polygon& poly = scene.polygons[p];
      std::vector<Vec3> outline;
      for (VertexId v : poly.vertices) outline.push_back(scene.vertices[v]);
      ReceiverMesh::Options mo;
      mo.polygon_id = p;
      ReceiverRecord rec;
      rec.polygon = p;
      rec.emitter = k;
      rec.normal = normal;
      rec.mesh = std::make_unique<ReceiverMesh>(ReceiverFrame::for_polygon(outline, poly.normal), outline, mo);
      dm.index_[size_t(k) * n + p] = int(dm.receivers_.size());
      dm.receivers_.push_back(std::move(rec));
    }
  st.receivers = long(dm.receivers_.size());

  auto t0 = Clock::now();
  const VoxelGrid grid(scene);
  const SceneAdjacency adj(scene);
  std::vector<ContactSegment> contacts;
  if (opt.d0) {
    contacts = d0_contacts(scene, grid, 1e-7 * scale);
    const auto crossing = interpenetration_contacts(scene, interpenetrating_objects(scene, 1e-6 * scale), 1e-9 * scale);
    contacts.insert(contacts.end(), crossing.begin(), crossing.end());
  }
  st.time_grid_s = since(t0);
  st.grid_resolution = std::to_string(grid.resolution().x()) + "x" + std::to_string(grid.resolution().y()) + "x" +
                       std::to_string(grid.resolution().z());
  const WedgeCaster caster(scene, adj, opt.use_grid ? &grid : nullptr);

  std::deque<EmitterContext> ctx;
  for (EmitterId k = 0; k < EmitterId(scene.emitters.size()); ++k) ctx.push_back(EmitterContext{k, {}, {}, {}, {}});
  Progress progress("mesh", long(scene.emitters.size()) * 2, opt.progress);

  auto mesh_emitter = [&](EmitterContext& c) {
    const Emitter& em = scene.emitters[c.k];
    // 1. The emitter EV wedges that are real events (§3.2.1).
    auto t = Clock::now();
    if (opt.emitter_ev) c.wedges = emitter_ev_wedges(scene, adj, c.k, 0, &c.counts);
    c.t_wedges = since(t);
    c.first_nonemitter = c.wedges.size();
    if (opt.nonemitter_ev) {  // §3.2.2, cast with the same caster after the emitter EV wedges
      t = Clock::now();
      std::vector<Wedge> more =
          nonemitter_ev_wedges(scene, adj, opt.use_grid ? &grid : nullptr, c.k, int(c.wedges.size()), &c.nonemitter);
      c.wedges.insert(c.wedges.end(), more.begin(), more.end());
      c.t_nonemitter = since(t);
    }
    // 2. Cast them (parallel; results per wedge so the insertion order is fixed).
    t = Clock::now();
    c.events.resize(c.wedges.size());
    struct Local { CastScratch scratch; CastCounters counters; };
    tbb::enumerable_thread_specific<Local> locals;
    auto cast_range = [&](size_t from, size_t to) {
      tbb::parallel_for(tbb::blocked_range<size_t>(from, to, 16), [&](const tbb::blocked_range<size_t>& r) {
        Local& l = locals.local();
        for (size_t i = r.begin(); i < r.end(); ++i) caster.cast(c.wedges[i], l.scratch, l.counters, c.events[i]);
      });
    };
    cast_range(0, c.first_nonemitter);
    const auto t_ne = Clock::now();
    cast_range(c.first_nonemitter, c.wedges.size());
    c.t_nonemitter_cast = since(t_ne);
    for (size_t i = c.first_nonemitter; i < c.wedges.size(); ++i) c.nonemitter.segments += long(c.events[i].size());
    for (const Local& l : locals) {
      c.cast.wedges += l.counters.wedges;
      c.cast.polygons_tested += l.counters.polygons_tested;
      c.cast.segments += l.counters.segments;
      c.cast.max_segments = std::max(c.cast.max_segments, l.counters.max_segments);
      c.cast.events += l.counters.events;
    }
    c.t_cast = since(t);
    progress.advance();
    // 3. Insert: D0 lines first, then the events in wedge order, each with the receiver's
    // last-inserted-edge hint (§3.1).
    t = Clock::now();
    auto insert = [&](PolygonId p, const Vec3& a, const Vec3& b, const Generator& g) {
      const int ri = dm.index_[size_t(c.k) * n + p];
      if (ri < 0) return;
      ReceiverMesh& m = *dm.receivers_[ri].mesh;
      const Vec2 a2 = m.frame().to_2d(a), b2 = m.frame().to_2d(b);
      if ((b2 - a2).norm() <= m.snap_tolerance()) return;
      const InsertResult r = m.insert(Curve::segment(a2, b2), g, m.last_hint());
      ++c.insertions;
      c.faces_crossed += r.faces_crossed;
    };
    for (const ContactSegment& cs : contacts) {
      Generator g;
      g.type = SurfaceType::D0Contact;
      g.emitter = c.k;
      g.ids = {cs.edge, -1, -1};
      insert(cs.receiver, cs.a, cs.b, g);
    }
    // The emitter's plane where it cuts a receiver: the emitter lights its front side only, so
    // beyond the trace it is seen from behind and gives nothing (the explicit backprojection is
    // empty there) — the trace bounds the lit part like a shadow boundary.
    for (const ReceiverRecord& rec : dm.receivers_) {
      if (rec.emitter != c.k) continue;
      Generator g;
      g.type = SurfaceType::EmitterPlane;
      g.emitter = c.k;
      g.ids = {c.k, -1, -1};
      for (const auto& [a, b] : plane_trace_on_polygon(scene, rec.polygon, em.normal, em.offset, 1e-9 * scale))
        insert(rec.polygon, a, b, g);
    }
    for (size_t i = 0; i < c.wedges.size(); ++i)
      for (const EventSegment& ev : c.events[i]) insert(ev.receiver, ev.a, ev.b, c.wedges[i].generator);
    c.t_insert = since(t);
    progress.advance();
  };

  tbb::task_arena arena(opt.threads > 0 ? opt.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(size_t(0), ctx.size(), [&](size_t i) { mesh_emitter(ctx[i]); });
  });
  progress.finish();

  // Statistics (paper Table 1 columns and more).
  long wedges = 0, insertions = 0, crossed = 0;
  double tested = 0, segments = 0;
  for (const EmitterContext& c : ctx) {
    wedges += c.cast.wedges;
    tested += double(c.cast.polygons_tested);
    segments += double(c.cast.segments);
    st.m_max = std::max(st.m_max, c.cast.max_segments);
    st.event_segments += c.cast.events;
    st.wedges_emitter_vertex_edge += c.counts.emitter_vertex_edge;
    st.wedges_emitter_edge_vertex += c.counts.emitter_edge_vertex;
    st.wedges_maximal += c.counts.maximal;
    st.wedge_candidates += c.counts.candidates;
    st.nonemitter_ev_vertices += c.nonemitter.vertices;
    st.nonemitter_ev_edges_examined += c.nonemitter.edges_examined;
    st.wedges_nonemitter_ev += c.nonemitter.surfaces;
    st.nonemitter_ev_segments += c.nonemitter.segments;
    st.time_nonemitter_ev_s += c.t_nonemitter;
    st.time_nonemitter_ev_cast_s += c.t_nonemitter_cast;
    insertions += c.insertions;
    crossed += c.faces_crossed;
    st.time_wedges_s += c.t_wedges;
    st.time_cast_s += c.t_cast;
    st.time_insert_s += c.t_insert;
  }
  for (EmitterContext& c : ctx) dm.wedges_.push_back(std::move(c.wedges));
  st.d0_segments = long(contacts.size());
  st.m_avg = wedges ? segments / double(wedges) : 0;
  st.l_avg = wedges ? tested / double(wedges) : 0;
  st.insertions = insertions;
  st.p_avg = insertions ? double(crossed) / double(insertions) : 0;
  for (const ReceiverRecord& r : dm.receivers_) st.s += r.mesh->num_faces() - 1;
  st.time_s = since(t_start);
  if (stats) *stats = st;
  return dm;
}

}  // namespace penumbra
