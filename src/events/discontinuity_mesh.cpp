#include "events/discontinuity_mesh.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <stdexcept>

#include "events/contacts.h"
#include "events/nonemitter_ev.h"
#include "events/receiver_horizon.h"
#include "events/voxel_grid.h"
#include "events/wedge_cast.h"
#include "scene/builder.h"
#include "util/progress.h"

namespace penumbra {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// What every emitter's stages read: the scene, the options and the scene-wide structures built
// once (grid, adjacency, D0 contact lines, the caster over them).
struct MeshingInputs {
  const Scene& scene;
  const MeshingOptions& opt;
  double scale;  // scene size, for the relative tolerances
  const VoxelGrid& grid;
  const SceneAdjacency& adj;
  const std::vector<ContactSegment>& contacts;
  const std::vector<char>& resting;  // vertices resting on another object's edge
  const WedgeCaster& caster;
  const EeeCaster& eee_caster;
};

// The receivers' meshes, ordered by (emitter, polygon), and the (emitter, polygon) -> record index.
struct Receivers {
  size_t n_polygons = 0;
  std::vector<ReceiverRecord> records;
  std::vector<int> index;  // emitter * n_polygons + polygon -> record, -1 none
  ReceiverMesh* mesh(EmitterId k, PolygonId p) {
    const int ri = index[size_t(k) * n_polygons + size_t(p)];
    return ri < 0 ? nullptr : records[ri].mesh.get();
  }
};

// One emitter's state through the stages: its surfaces (wedges), their visible segments, and
// the counters and timings the statistics stage sums.
struct EmitterContext {
  EmitterId k;
  std::vector<Wedge> wedges;
  std::vector<std::vector<EventSegment>> events;  // per wedge
  CastCounters cast;
  WedgeCounts counts;
  NonEmitterEvCounts nonemitter{};
  EeeCounts eee{};
  size_t first_nonemitter = 0;  // wedges from here on are non-emitter EV
  double t_nonemitter = 0, t_nonemitter_cast = 0;
  double t_wedges = 0, t_cast = 0, t_insert = 0;
  long insertions = 0, faces_crossed = 0;
  size_t first_horizon = 0;           // wedges from here on lie in a receiver's plane, not cast
  std::vector<EventSegment> horizon;  // their one segment each
};

// Stage 1, receivers: a mesh, bounded by the polygon's outline, for every polygon that can
// receive light from each emitter.
Receivers make_receivers(const Scene& scene, double scale, const std::vector<EmitterId>& emitters) {
  Receivers r;
  r.n_polygons = scene.polygons.size();
  r.index.assign(r.n_polygons * scene.emitters.size(), -1);
  // Each (emitter, polygon) slot is made on its own (in parallel), then kept in slot order.
  std::vector<ReceiverRecord> slot(emitters.size() * r.n_polygons);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, slot.size(), 16), [&](const tbb::blocked_range<size_t>& range) {
    for (size_t i = range.begin(); i < range.end(); ++i) {
      const EmitterId k = emitters[i / r.n_polygons];
      const PolygonId p = PolygonId(i % r.n_polygons);
      Vec3 normal;
      if (!receives_from(scene, p, k, 1e-9 * scale, &normal)) continue;
      const Polygon& poly = scene.polygons[p];
      std::vector<Vec3> outline;
      for (VertexId v : poly.vertices) outline.push_back(scene.vertices[v]);
      ReceiverMesh::Options mo;
      mo.polygon_id = p;
      ReceiverRecord& rec = slot[i];
      rec.polygon = p;
      rec.emitter = k;
      rec.normal = normal;
      rec.mesh = std::make_unique<ReceiverMesh>(ReceiverFrame::for_polygon(outline, poly.normal), outline, mo);
    }
  });
  for (ReceiverRecord& rec : slot) {
    if (!rec.mesh) continue;
    r.index[size_t(rec.emitter) * r.n_polygons + size_t(rec.polygon)] = int(r.records.size());
    r.records.push_back(std::move(rec));
  }
  return r;
}

// The D0 lines, the same for every emitter (§3.2): where a blocker's edge touches a receiver,
// and where two objects interpenetrate (beyond the paper; the scene validation warns).
std::vector<ContactSegment> find_contacts(const Scene& scene, const VoxelGrid& grid, double scale) {
  std::vector<ContactSegment> contacts = d0_contacts(scene, grid, kContactTolerance * scale);
  const auto crossing = interpenetration_contacts(scene, interpenetrating_objects(scene, 1e-6 * scale), 1e-9 * scale);
  contacts.insert(contacts.end(), crossing.begin(), crossing.end());
  return contacts;
}

// Stage 2a, surfaces: the emitter EV wedges that are real events (§3.2.1), then the non-emitter
// EV wedges whose plane cuts the emitter (§3.2.2). A new event class appends its surfaces here
// (their generators' surface index is their position in c.wedges).
void identify_wedges(const MeshingInputs& in, const Receivers& recs, EmitterContext& c) {
  auto t = Clock::now();
  if (in.opt.emitter_ev) c.wedges = emitter_ev_wedges(in.scene, in.adj, c.k, 0, &c.counts, &in.resting);
  c.t_wedges = since(t);
  c.first_nonemitter = c.wedges.size();
  if (in.opt.nonemitter_ev) {
    t = Clock::now();
    std::vector<Wedge> more = nonemitter_ev_wedges(in.scene, in.adj, in.opt.use_grid ? &in.grid : nullptr, c.k,
                                                   int(c.wedges.size()), &c.nonemitter, &in.resting);
    c.wedges.insert(c.wedges.end(), more.begin(), more.end());
    c.t_nonemitter = since(t);
  }
  // The events in a receiver's own plane (events/receiver_horizon.h): made on the receiver, not
  // cast; each is kept as the wedge of its generator (the plane through its emitter edge and the
  // vertex or piercing point its line passes), with its one segment.
  c.first_horizon = c.wedges.size();
  if (!in.opt.emitter_ev) return;
  t = Clock::now();
  const Emitter& em = in.scene.emitters[c.k];
  // Found per receiver in parallel, appended in receiver order (the same wedges as one pass).
  std::vector<std::vector<HorizonSegment>> found(recs.records.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, recs.records.size(), 4), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i < r.end(); ++i)
      if (recs.records[i].emitter == c.k)
        found[i] = receiver_horizon_events(in.scene, in.adj, in.opt.use_grid ? &in.grid : nullptr, c.k,
                                           recs.records[i].polygon, in.contacts);
  });
  for (size_t ri = 0; ri < recs.records.size(); ++ri) {
    const ReceiverRecord& rec = recs.records[ri];
    for (const HorizonSegment& h : found[ri]) {
      Wedge w;
      w.generator = h.generator;
      w.generator.surface = int(c.wedges.size());
      w.blk_a = w.blk_b = h.through;
      const SurfaceType type = h.generator.type;
      if (type == SurfaceType::EmitterEdgeVertex || type == SurfaceType::EeEE) {
        const int E = h.generator.ids[0];
        w.gen_a = em.vertices[E], w.gen_b = em.vertices[em.next(E)];
        w.normal = (w.gen_b - w.gen_a).cross(h.through - w.gen_a);
      } else {  // rays from the horizon point the line passes: plane (v, e), or across the receiver
        w.gen_a = w.gen_b = h.from, w.from_point = true;
        const Edge& e = in.scene.edges[h.generator.ids[1]];
        const Vec3 &e0 = in.scene.vertices[e.v0], &e1 = in.scene.vertices[e.v1];
        w.normal = type == SurfaceType::NonEmitterEV ? Vec3((e1 - e0).cross(in.scene.vertices[h.generator.ids[0]] - e0))
                                                     : Vec3((h.through - h.from).cross(rec.normal));
      }
      w.normal.normalize();
      w.offset = w.normal.dot(w.gen_a);
      c.wedges.push_back(w);
      c.horizon.push_back({rec.polygon, h.a, h.b, 0, 1});
    }
  }
  c.t_wedges += since(t);
}

// Stage 2b, cast: the visible segments of every wedge (parallel; results kept per wedge so the
// insertion order does not depend on the schedule).
void cast_wedges(const MeshingInputs& in, EmitterContext& c) {
  const auto t = Clock::now();
  c.events.resize(c.wedges.size());
  struct Local {
    CastScratch scratch;
    CastCounters counters;
  };
  tbb::enumerable_thread_specific<Local> locals;
  auto cast_range = [&](size_t from, size_t to) {
    tbb::parallel_for(tbb::blocked_range<size_t>(from, to, 16), [&](const tbb::blocked_range<size_t>& r) {
      Local& l = locals.local();
      for (size_t i = r.begin(); i < r.end(); ++i) in.caster.cast(c.wedges[i], l.scratch, l.counters, c.events[i]);
    });
  };
  cast_range(0, c.first_nonemitter);
  const auto t_ne = Clock::now();
  cast_range(c.first_nonemitter, c.first_horizon);
  c.t_nonemitter_cast = since(t_ne);
  for (size_t i = c.first_nonemitter; i < c.first_horizon; ++i) c.nonemitter.segments += long(c.events[i].size());
  for (size_t i = c.first_horizon; i < c.wedges.size(); ++i) c.events[i] = {c.horizon[i - c.first_horizon]};
  for (const Local& l : locals) {
    c.cast.wedges += l.counters.wedges;
    c.cast.polygons_tested += l.counters.polygons_tested;
    c.cast.segments += l.counters.segments;
    c.cast.max_segments = std::max(c.cast.max_segments, l.counters.max_segments);
    c.cast.events += l.counters.events;
  }
  c.t_cast = since(t);
}

// One segment to insert into a receiver's mesh, in the order that receiver gets them.
struct PendingSegment {
  Vec3 a, b;
  Generator g;
};

// Inserts each receiver's segments in their order, the receivers in parallel: a mesh depends
// only on the sequence of its own insertions (and its last-inserted-edge hint), so the meshes do
// not depend on the thread count or the schedule. `pending` is indexed by receiver record.
// Returns the insertions made (segments longer than the mesh's snap tolerance) and the faces
// they crossed.
std::pair<long, long> insert_per_receiver(Receivers& recs, const std::vector<std::vector<PendingSegment>>& pending) {
  std::vector<size_t> order;  // the receivers with work, the busiest first (balance only)
  for (size_t r = 0; r < pending.size(); ++r)
    if (!pending[r].empty()) order.push_back(r);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t x, size_t y) { return pending[x].size() > pending[y].size(); });
  std::vector<std::pair<long, long>> made(order.size(), {0, 0});
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, order.size(), 1),
      [&](const tbb::blocked_range<size_t>& range) {
        for (size_t i = range.begin(); i < range.end(); ++i) {
          ReceiverMesh& m = *recs.records[order[i]].mesh;
          for (const PendingSegment& s : pending[order[i]]) {
            const Vec2 a2 = m.frame().to_2d(s.a), b2 = m.frame().to_2d(s.b);
            if ((b2 - a2).norm() <= m.snap_tolerance()) continue;
            const InsertResult r = m.insert(Curve::segment(a2, b2), s.g, m.last_hint());
            ++made[i].first;
            made[i].second += r.faces_crossed;
          }
        }
      },
      tbb::simple_partitioner());
  std::pair<long, long> sum{0, 0};
  for (const auto& [n, f] : made) sum.first += n, sum.second += f;
  return sum;
}

// Stage 3, insert: D0 lines first, then the emitter plane's traces, then the events in wedge
// order, each with the receiver's last-inserted-edge hint (§3.1). Each receiver gets its own
// segments in that order; the receivers are filled in parallel (insert_per_receiver).
void insert_events(const MeshingInputs& in, Receivers& recs, EmitterContext& c) {
  const auto t = Clock::now();
  const Emitter& em = in.scene.emitters[c.k];
  std::vector<std::vector<PendingSegment>> pending(recs.records.size());
  auto add = [&](PolygonId p, const Vec3& a, const Vec3& b, const Generator& g) {
    const int ri = recs.index[size_t(c.k) * recs.n_polygons + size_t(p)];
    if (ri >= 0) pending[size_t(ri)].push_back({a, b, g});
  };
  for (const ContactSegment& cs : in.contacts) {
    Generator g;
    g.type = SurfaceType::D0Contact;
    g.emitter = c.k;
    g.ids = {cs.edge, -1, -1};
    add(cs.receiver, cs.a, cs.b, g);
  }
  // The emitter's plane where it cuts a receiver: the emitter lights its front side only, so
  // beyond the trace it is seen from behind and gives nothing (the explicit backprojection is
  // empty there) — the trace bounds the lit part like a shadow boundary.
  for (const ReceiverRecord& rec : recs.records) {
    if (rec.emitter != c.k) continue;
    Generator g;
    g.type = SurfaceType::EmitterPlane;
    g.emitter = c.k;
    g.ids = {c.k, -1, -1};
    for (const auto& [a, b] : plane_trace_on_polygon(in.scene, rec.polygon, em.normal, em.offset, 1e-9 * in.scale))
      add(rec.polygon, a, b, g);
  }
  for (size_t i = 0; i < c.wedges.size(); ++i)
    for (const EventSegment& ev : c.events[i]) add(ev.receiver, ev.a, ev.b, c.wedges[i].generator);
  const auto [made, crossed] = insert_per_receiver(recs, pending);
  c.insertions += made;
  c.faces_crossed += crossed;
  c.t_insert = since(t);
}

// Stage 3b, EEE surfaces (§3.3): E_eEE found from the tags the EV insertions left on the mesh
// vertices (so after stage 3), non-emitter EEE from the volumes between edges and the emitter;
// cast and inserted in surface order. Their surface ids follow the wedges'.
void insert_eee_events(const MeshingInputs& in, Receivers& recs, EmitterContext& c) {
  if (!in.opt.eeee && !in.opt.eee) return;
  std::vector<const ReceiverMesh*> meshes;
  for (const ReceiverRecord& rec : recs.records)
    if (rec.emitter == c.k) meshes.push_back(rec.mesh.get());
  std::vector<EeeSurface> surfaces;
  std::vector<std::array<int, 3>> crossing;
  // The edge volumes, traced once for the three searches that read them.
  const EeeEdgeVolumes volumes = trace_edge_volumes(in.scene, in.opt.use_grid ? &in.grid : nullptr, c.k, &c.eee);
  if (in.opt.eeee)
    surfaces = eeee_surfaces(in.scene, in.opt.use_grid ? &in.grid : nullptr, c.k, c.wedges, meshes,
                             int(c.wedges.size()), &c.eee, &crossing, &volumes);
  if (in.opt.eee) {
    std::vector<EeeSurface> more = nonemitter_eee_surfaces(in.scene, in.adj, in.opt.use_grid ? &in.grid : nullptr, c.k,
                                                           int(c.wedges.size() + surfaces.size()), &c.eee, &volumes);
    surfaces.insert(surfaces.end(), std::make_move_iterator(more.begin()), std::make_move_iterator(more.end()));
  }
  insert_eee_surfaces(
      in.scene, in.eee_caster, surfaces, [&](PolygonId p) { return recs.mesh(c.k, p); }, c.eee);
  // Coplanar crossing edges: the E_eEE surface is the plane (E, crossing), a wedge; coplanar
  // edges: fans in their plane from the ends of the emitter's chord.
  std::vector<Wedge> planes = eeee_crossing_wedges(in.scene, c.k, crossing, int(c.wedges.size() + surfaces.size()));
  c.eee.eeee_crossing_wedges += long(planes.size());
  if (in.opt.eeee) {
    const std::vector<Wedge> fans =
        eeee_coplanar_wedges(in.scene, in.adj, in.opt.use_grid ? &in.grid : nullptr, c.k,
                             int(c.wedges.size() + surfaces.size() + planes.size()), &c.eee, &volumes);
    planes.insert(planes.end(), fans.begin(), fans.end());
    const std::vector<Wedge> parallel =
        eeee_parallel_wedges(in.scene, in.opt.use_grid ? &in.grid : nullptr, c.k, c.wedges,
                             int(c.wedges.size() + surfaces.size() + planes.size()), &c.eee);
    planes.insert(planes.end(), parallel.begin(), parallel.end());
  }
  // Cast in parallel, inserted in wedge order per receiver (the mesh does not depend on the
  // schedule); timed with the E_eEE surfaces' casting and insertion.
  auto t = Clock::now();
  std::vector<std::vector<EventSegment>> cast(planes.size());
  struct Local {
    CastScratch scratch;
    CastCounters counters;
  };
  tbb::enumerable_thread_specific<Local> locals;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, planes.size(), 16), [&](const tbb::blocked_range<size_t>& r) {
    Local& l = locals.local();
    for (size_t i = r.begin(); i < r.end(); ++i) in.caster.cast(planes[i], l.scratch, l.counters, cast[i]);
  });
  c.eee.time_cast_s += since(t);
  t = Clock::now();
  std::vector<std::vector<PendingSegment>> pending(recs.records.size());
  for (size_t i = 0; i < planes.size(); ++i)
    for (const EventSegment& ev : cast[i]) {
      const int ri = recs.index[size_t(c.k) * recs.n_polygons + size_t(ev.receiver)];
      if (ri >= 0) pending[size_t(ri)].push_back({ev.a, ev.b, planes[i].generator});
    }
  c.eee.eeee_segments += insert_per_receiver(recs, pending).first;
  c.eee.time_insert_s += since(t);
}

// Stage 4, statistics: the paper's Table 1 columns (and Table 2's EV columns) summed over the
// emitters; timings are summed over emitters too (they ran in parallel).
void collect_statistics(const std::deque<EmitterContext>& ctx, const Receivers& recs, MeshingStats& st) {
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
    accumulate(st.eee, c.eee);
    st.horizon_segments += long(c.horizon.size());
    insertions += c.insertions;
    crossed += c.faces_crossed;
    st.time_wedges_s += c.t_wedges;
    st.time_cast_s += c.t_cast;
    st.time_insert_s += c.t_insert;
  }
  st.m_avg = wedges ? segments / double(wedges) : 0;
  st.l_avg = wedges ? tested / double(wedges) : 0;
  st.insertions = insertions;
  st.p_avg = insertions ? double(crossed) / double(insertions) : 0;
  for (const ReceiverRecord& r : recs.records) st.s += r.mesh->num_faces() - 1;
}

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

MeshingSceneIndex::MeshingSceneIndex(const Scene& scene, bool with_d0)
    : grid(scene), adjacency(scene), d0(with_d0), scale(std::max(1e-300, scene.bounds().extent())) {
  const auto t0 = Clock::now();
  if (d0) contacts = find_contacts(scene, grid, scale);
  resting = vertices_resting_on_edges(scene, adjacency, grid, kContactTolerance * scale);
  time_s = since(t0);
}

DiscontinuityMesh build_discontinuity_mesh(const Scene& scene, const MeshingOptions& opt, MeshingStats* stats) {
  const auto t0 = Clock::now();
  const MeshingSceneIndex index(scene, opt.d0);
  const double t_index = since(t0);
  DiscontinuityMesh dm = build_discontinuity_mesh(scene, index, opt, stats);
  if (stats) stats->time_grid_s += t_index, stats->time_s += t_index;
  return dm;
}

DiscontinuityMesh build_discontinuity_mesh(const Scene& scene, const MeshingSceneIndex& index,
                                           const MeshingOptions& opt, MeshingStats* stats) {
  const auto t_start = Clock::now();
  MeshingStats st;
  st.n = long(scene.polygons.size());
  st.e = long(scene.edges.size());
  st.grid = opt.use_grid;
  const double scale = std::max(1e-300, scene.bounds().extent());
  // The emitters meshed, in increasing order (records stay ordered by (emitter, polygon)).
  std::vector<EmitterId> meshed = opt.emitters;
  if (meshed.empty())
    for (EmitterId k = 0; k < EmitterId(scene.emitters.size()); ++k) meshed.push_back(k);
  std::sort(meshed.begin(), meshed.end());
  meshed.erase(std::unique(meshed.begin(), meshed.end()), meshed.end());
  for (EmitterId k : meshed)
    if (k < 0 || k >= EmitterId(scene.emitters.size()))
      throw std::invalid_argument("build_discontinuity_mesh: no emitter " + std::to_string(k));
  st.emitters = long(meshed.size());

  tbb::task_arena arena(opt.threads > 0 ? opt.threads : tbb::task_arena::automatic);
  Receivers recs = arena.execute([&] { return make_receivers(scene, scale, meshed); });
  st.receivers = long(recs.records.size());

  // Scene-wide structures, shared read-only by every emitter's stages: the index's, with its
  // contacts unless this scene's size (its emitters moved) changes their tolerance.
  const auto t0 = Clock::now();
  const VoxelGrid& grid = index.grid;
  const SceneAdjacency& adj = index.adjacency;
  const bool reuse = index.d0 && index.scale == scale;
  const std::vector<ContactSegment> recomputed =
      opt.d0 && !reuse ? find_contacts(scene, grid, scale) : std::vector<ContactSegment>{};
  const std::vector<ContactSegment>& contacts = opt.d0 && reuse ? index.contacts : recomputed;
  st.time_grid_s = since(t0);
  st.grid_resolution = std::to_string(grid.resolution().x()) + "x" + std::to_string(grid.resolution().y()) + "x" +
                       std::to_string(grid.resolution().z());
  const WedgeCaster caster(scene, adj, opt.use_grid ? &grid : nullptr);
  const EeeCaster eee_caster(scene, adj, opt.use_grid ? &grid : nullptr);
  const std::vector<char> resting_here = index.scale == scale
                                             ? std::vector<char>{}
                                             : vertices_resting_on_edges(scene, adj, grid, kContactTolerance * scale);
  const std::vector<char>& resting = index.scale == scale ? index.resting : resting_here;
  const MeshingInputs in{scene, opt, scale, grid, adj, contacts, resting, caster, eee_caster};

  // Emitters are independent (each has its own receiver meshes) and run in parallel.
  std::deque<EmitterContext> ctx;
  for (EmitterId k : meshed) {
    ctx.emplace_back();  // every counter and list value-initialized
    ctx.back().k = k;
  }
  Progress progress("mesh", long(meshed.size()) * 2, opt.progress);
  arena.execute([&] {
    tbb::parallel_for(size_t(0), ctx.size(), [&](size_t i) {
      EmitterContext& c = ctx[i];
      identify_wedges(in, recs, c);
      cast_wedges(in, c);
      progress.advance();
      insert_events(in, recs, c);
      insert_eee_events(in, recs, c);
      progress.advance();
    });
  });
  progress.finish();

  collect_statistics(ctx, recs, st);
  st.d0_segments = long(contacts.size());
  DiscontinuityMesh dm;
  dm.scene_ = &scene;
  dm.receivers_ = std::move(recs.records);
  dm.index_ = std::move(recs.index);
  dm.wedges_.resize(scene.emitters.size());
  for (EmitterContext& c : ctx) dm.wedges_[size_t(c.k)] = std::move(c.wedges);
  st.time_s = since(t_start);
  if (stats) *stats = st;
  return dm;
}

}  // namespace penumbra
