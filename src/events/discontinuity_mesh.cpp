#include "events/discontinuity_mesh.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <deque>

#include "accel/ray_tracer.h"
#include "backprojection/explicit.h"
#include "events/contacts.h"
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
  double t_wedges = 0, t_cast = 0, t_insert = 0, t_classify = 0;
  long insertions = 0, faces_crossed = 0, classify_explicit = 0, classify_covered = 0;
};

// A cheap, conservative umbra proof: one convex blocker, lying strictly between x and the
// emitter plane, whose central projection through x contains every emitter vertex with a
// margin. False means "not proven" (the caller then asks the exact explicit backprojection).
bool covered_by_one_blocker(const Scene& scene, const RayTracer& tracer, const Emitter& em, const Vec3& x,
                            std::vector<PolygonId>& blockers) {
  const double H = em.normal.dot(x) - em.offset;  // height of x above the emitter plane
  if (!(H > 0)) return false;
  tracer.polygons_in_pyramid(x, em.vertices, blockers);
  const Vec3 u = (em.vertices[1] - em.vertices[0]).normalized(), v = em.normal.cross(u);
  std::vector<Vec2> proj;
  for (PolygonId b : blockers) {
    const Polygon& p = scene.polygons[b];
    proj.clear();
    bool ok = true;
    for (VertexId vid : p.vertices) {
      const Vec3& q = scene.vertices[vid];
      const double h = em.normal.dot(q) - em.offset;
      if (!(h > 1e-9 * H && h < (1 - 1e-9) * H)) { ok = false; break; }
      const Vec3 pq = x + (q - x) * (H / (H - h)) - em.vertices[0];
      proj.emplace_back(pq.dot(u), pq.dot(v));
    }
    if (!ok) continue;
    // Orientation of the projected loop, then every emitter vertex strictly inside every edge
    // (a convex loop: all turns of one sign).
    double area2 = 0;
    for (size_t i = 0; i < proj.size(); ++i) {
      const Vec2 &a = proj[i], &c = proj[(i + 1) % proj.size()];
      area2 += a.x() * c.y() - a.y() * c.x();
    }
    if (area2 == 0) continue;
    const double sgn = area2 > 0 ? 1.0 : -1.0;
    double size = 0;
    for (const Vec2& a : proj) size = std::max(size, a.norm());
    const double margin = 1e-9 * size * size;
    for (size_t i = 0; ok && i < proj.size(); ++i) {
      const Vec2 &a = proj[i], &c = proj[(i + 1) % proj.size()], &d = proj[(i + 2) % proj.size()];
      const Vec2 e = c - a, f = d - c;
      if (sgn * (e.x() * f.y() - e.y() * f.x()) < -margin) ok = false;  // reflex: not convex
      for (const Vec3& s3 : em.vertices) {
        const Vec3 ds = s3 - em.vertices[0];
        const Vec2 s(ds.dot(u), ds.dot(v));
        if (sgn * (e.x() * (s.y() - a.y()) - e.y() * (s.x() - a.x())) <= margin) { ok = false; break; }
      }
    }
    if (ok) return true;
  }
  return false;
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

DiscontinuityMesh build_discontinuity_mesh(const Scene& scene, const RayTracer& tracer, const MeshingOptions& opt,
                                           MeshingStats* stats) {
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
  if (opt.d0) contacts = d0_contacts(scene, grid, 1e-7 * scale);
  st.time_grid_s = since(t0);
  st.grid_resolution = std::to_string(grid.resolution().x()) + "x" + std::to_string(grid.resolution().y()) + "x" +
                       std::to_string(grid.resolution().z());
  const WedgeCaster caster(scene, adj, opt.use_grid ? &grid : nullptr);
  const ExplicitBackprojector explicit_bp(scene, tracer);

  std::deque<EmitterContext> ctx;
  for (EmitterId k = 0; k < EmitterId(scene.emitters.size()); ++k) ctx.push_back(EmitterContext{k, {}, {}, {}, {}});
  Progress progress("mesh", long(scene.emitters.size()) * 3, opt.progress);

  auto mesh_emitter = [&](EmitterContext& c) {
    const Emitter& em = scene.emitters[c.k];
    // 1. The emitter EV wedges that are real events (§3.2.1).
    auto t = Clock::now();
    if (opt.emitter_ev) c.wedges = emitter_ev_wedges(scene, adj, c.k, 0, &c.counts);
    c.t_wedges = since(t);
    // 2. Cast them (parallel; results per wedge so the insertion order is fixed).
    t = Clock::now();
    c.events.resize(c.wedges.size());
    struct Local { CastScratch scratch; CastCounters counters; };
    tbb::enumerable_thread_specific<Local> locals;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, c.wedges.size(), 16), [&](const tbb::blocked_range<size_t>& r) {
      Local& l = locals.local();
      for (size_t i = r.begin(); i < r.end(); ++i) caster.cast(c.wedges[i], l.scratch, l.counters, c.events[i]);
    });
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
    // 4. Classify faces (§3.2.1). The boundary of the light region is made of maximal EV
    // surfaces only (a plane separating the emitter from a blocker), so a face with an event
    // edge that is not maximal, or a maximal edge seen from its dark side, cannot be light;
    // faces whose event edges are all maximal and lit (or D0, or none) are light candidates —
    // candidates only, since a blocker whose penumbra covers the whole receiver leaves no edge on
    // it. One exact explicit backprojection at the face's interior point settles a candidate, and
    // an unoccluded shadow ray from that point to the emitter proves a non-candidate penumbral;
    // the explicit computation separates umbra from penumbra only where every probe is blocked.
    t = Clock::now();
    std::vector<Vec3> probes;
    std::vector<PolygonId> blockers;
    {
      Vec3 centroid = Vec3::Zero();
      for (const Vec3& v : em.vertices) centroid += v;
      centroid /= double(em.vertices.size());
      probes.push_back(centroid);
      for (const Vec3& v : em.vertices) probes.push_back(v + 1e-3 * (centroid - v));
    }
    auto classify_explicit = [&](const Vec3& x) {
      ++c.classify_explicit;
      const BackprojectionInstance inst = explicit_bp.compute(c.k, x);
      return inst.empty() ? FaceClass::Umbra : (inst.full(em) ? FaceClass::Light : FaceClass::Penumbra);
    };
    for (ReceiverRecord& rec : dm.receivers_) {
      if (rec.emitter != c.k) continue;
      ReceiverMesh& m = *rec.mesh;
      const ReceiverFrame& fr = m.frame();
      for (int fi = 1; fi < m.num_faces(); ++fi) {
        const FaceHandle f(fi);
        bool candidate = true;
        for (HalfedgeHandle h : m.boundary_halfedges(f)) {
          const Vec2 tan = m.curve(h).tangent_out(true);
          const Vec2 left2(-tan.y(), tan.x());  // the face lies to the left of its half-edges
          const Vec3 left = left2.x() * fr.u + left2.y() * fr.v;
          for (const Generator& g : m.generators(m.edge(h))) {
            if (g.type == SurfaceType::PolygonBoundary || g.type == SurfaceType::D0Contact || g.type == SurfaceType::EmitterPlane)
              continue;  // the emitter plane's trace bounds light faces too (umbra beyond it)
            const bool wedge_gen = g.type == SurfaceType::EmitterVertexEdge || g.type == SurfaceType::EmitterEdgeVertex;
            if (!wedge_gen || !g.maximal || g.surface < 0) {
              candidate = false;
              continue;
            }
            const double side = c.wedges[g.surface].normal.dot(left);
            if (!(side != 0 && (side > 0 ? 1 : -1) == c.wedges[g.surface].emitter_side)) candidate = false;
          }
        }
        const Vec3 x = fr.to_3d(m.interior_point(f));
        FaceClass cls;
        if (!(em.normal.dot(x) - em.offset > 0)) {
          cls = FaceClass::Umbra;  // behind the emitter's plane: the emitter is seen from behind
        } else if (candidate) {
          cls = classify_explicit(x);
        } else {
          const Vec3 origin = x + 1e-7 * scale * rec.normal;
          bool seen = false;
          for (const Vec3& q : probes)
            if (rec.normal.dot(q - origin) > 0 && !tracer.occluded(origin, q - origin, 0.0, 1.0 - 1e-9)) {
              seen = true;
              break;
            }
          if (seen) cls = FaceClass::Penumbra;
          else if (covered_by_one_blocker(scene, tracer, em, x, blockers)) cls = FaceClass::Umbra, ++c.classify_covered;
          else cls = classify_explicit(x);
        }
        m.set_face_class(f, cls);
      }
      // Penumbral groups: connected penumbra faces across event edges.
      rec.penumbral_group.assign(m.num_faces(), -1);
      int groups = 0;
      for (int fi = 1; fi < m.num_faces(); ++fi) {
        if (m.face_class(FaceHandle(fi)) != FaceClass::Penumbra || rec.penumbral_group[fi] >= 0) continue;
        std::vector<int> stack{fi};
        rec.penumbral_group[fi] = groups;
        while (!stack.empty()) {
          const int g = stack.back();
          stack.pop_back();
          for (HalfedgeHandle h : m.boundary_halfedges(FaceHandle(g))) {
            const int nb = m.neighbour(h).i;
            if (nb <= 0 || rec.penumbral_group[nb] >= 0 || m.face_class(FaceHandle(nb)) != FaceClass::Penumbra) continue;
            rec.penumbral_group[nb] = groups;
            stack.push_back(nb);
          }
        }
        ++groups;
      }
    }
    c.t_classify = since(t);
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
    insertions += c.insertions;
    crossed += c.faces_crossed;
    st.classify_explicit += c.classify_explicit;
    st.classify_covered += c.classify_covered;
    st.time_wedges_s += c.t_wedges;
    st.time_cast_s += c.t_cast;
    st.time_insert_s += c.t_insert;
    st.time_classify_s += c.t_classify;
  }
  for (EmitterContext& c : ctx) dm.wedges_.push_back(std::move(c.wedges));
  st.d0_segments = long(contacts.size());
  st.m_avg = wedges ? segments / double(wedges) : 0;
  st.l_avg = wedges ? tested / double(wedges) : 0;
  st.insertions = insertions;
  st.p_avg = insertions ? double(crossed) / double(insertions) : 0;
  for (const ReceiverRecord& r : dm.receivers_) {
    st.s += r.mesh->num_faces() - 1;
    for (int fi = 1; fi < r.mesh->num_faces(); ++fi) {
      const FaceClass cls = r.mesh->face_class(FaceHandle(fi));
      st.faces_light += cls == FaceClass::Light;
      st.faces_penumbra += cls == FaceClass::Penumbra;
      st.faces_umbra += cls == FaceClass::Umbra;
    }
    int g = -1;
    for (int id : r.penumbral_group) g = std::max(g, id);
    st.penumbral_groups += g + 1;
  }
  st.time_s = since(t_start);
  if (stats) *stats = st;
  return dm;
}

}  // namespace penumbra
