#include "backprojection/verifier.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "accel/ray_tracer.h"
#include "backprojection/explicit.h"
#include "geometry/irradiance.h"
#include "geometry/predicates.h"
#include "util/random.h"

namespace penumbra {

const char* const kWrongListsLabel =
    "no event inside the face (the explicit backprojection is the same at every checked point): its lists are "
    "wrong (an incremental update, or a start, that the checks let through)";

const char* const kInaccurateLabel =
    "none (the same backprojection at every checked point): the irradiance of its lists differs from the explicit "
    "instance's (Eq. 1 evaluation)";

namespace {

std::set<BpElement> elements_of(const BackprojectionInstance& inst) {
  std::set<BpElement> s;
  for (const BpPolygon& p : inst.polygons) {
    for (const BpVertex& v : p.outer.vertices) s.insert(v.element);
    for (const BpLoop& h : p.holes)
      for (const BpVertex& v : h.vertices) s.insert(v.element);
  }
  return s;
}

std::string guess_missing(const Scene& scene, const BackprojectionInstance& got, const BackprojectionInstance& want) {
  const auto a = elements_of(got), b = elements_of(want);
  std::vector<BpElement> diff;
  std::set_symmetric_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(diff));
  auto share_vertex = [&](int e1, int e2) {
    if (e1 < 0 || e2 < 0) return false;
    const Edge &x = scene.edges[e1], &y = scene.edges[e2];
    return x.v0 == y.v0 || x.v0 == y.v1 || x.v1 == y.v0 || x.v1 == y.v1;
  };
  bool eee = false, nev = false, trace = false;
  for (const BpElement& e : diff) {
    if (e.type == BpElement::Type::SceneEdgeSceneEdge) {
      if (is_plane_trace(e.a) || is_plane_trace(e.b))
        trace = true;
      else if (share_vertex(e.a, e.b))
        nev = true;
      else
        eee = true;
    } else if (e.type == BpElement::Type::EmitterEdgeSceneEdge && is_plane_trace(e.b)) {
      trace = true;
    }
  }
  if (diff.empty()) return "none (same elements, different order: a rule or grouping error)";
  if (eee) return "E_eEE or EEE (crossing of two unconnected projected edges)";
  if (trace) return "blocker crossing the emitter plane (plane trace)";
  if (nev) return "non-emitter EV (projected scene vertex against a projected scene edge)";
  return "emitter EV (a meshing or update-rule error: these events are all in the mesh)";
}

// The visible region of an instance as loops of points, normalized so that the names of
// coincident lines do not matter: zero-length edges and vertices between collinear edges are
// dropped, and a loop that passes twice through a point (two pieces touching at a vertex, as an
// explicit result may give them) is split there.
std::vector<std::vector<Vec3>> region_loops(const BackprojectionInstance& inst, double eps) {
  std::vector<std::vector<Vec3>> raw, out;
  for (const BpPolygon& p : inst.polygons) {
    raw.emplace_back();
    for (const BpVertex& v : p.outer.vertices) raw.back().push_back(v.position);
    for (const BpLoop& h : p.holes) {
      raw.emplace_back();
      for (const BpVertex& v : h.vertices) raw.back().push_back(v.position);
    }
  }
  while (!raw.empty()) {
    std::vector<Vec3> L = std::move(raw.back());
    raw.pop_back();
    for (bool changed = true; changed && L.size() >= 3;) {
      changed = false;
      for (size_t i = 0; i < L.size() && L.size() >= 3; ++i) {
        const Vec3 &a = L[(i + L.size() - 1) % L.size()], &b = L[i], &c = L[(i + 1) % L.size()];
        const Vec3 u = b - a, w = c - b;
        if (u.norm() <= eps || (u.cross(w).norm() <= eps * (u.norm() + w.norm()) && u.dot(w) > 0)) {
          L.erase(L.begin() + long(i));
          changed = true;
        }
      }
    }
    if (L.size() < 3) continue;
    bool split = false;
    for (size_t i = 0; i < L.size() && !split; ++i)
      for (size_t j = i + 1; j < L.size() && !split; ++j)
        if ((L[i] - L[j]).norm() <= eps) {
          raw.emplace_back(L.begin() + long(i), L.begin() + long(j));
          std::vector<Vec3> rest(L.begin(), L.begin() + long(i));
          rest.insert(rest.end(), L.begin() + long(j), L.end());
          raw.push_back(std::move(rest));
          split = true;
        }
    if (split) continue;
    out.push_back(std::move(L));
  }
  return out;
}

// Same visible region at the point, whatever the names of coincident lines: every loop of one
// matches a loop of the other point by point (within eps) from some starting vertex. The start
// is searched, not taken as the smallest point: coincident lines' crossings differ by rounding,
// which reorders points that tie.
}  // namespace

bool same_visible_region(const BackprojectionInstance& a, const BackprojectionInstance& b, double eps) {
  const auto la = region_loops(a, eps), lb = region_loops(b, eps);
  if (la.size() != lb.size()) return false;
  auto matches = [&](const std::vector<Vec3>& x, const std::vector<Vec3>& y) {
    if (x.size() != y.size()) return false;
    for (size_t r = 0; r < y.size(); ++r) {
      bool all = true;
      for (size_t i = 0; i < x.size() && all; ++i) all = (x[i] - y[(i + r) % y.size()]).norm() <= eps;
      if (all) return true;
    }
    return false;
  };
  std::vector<char> used(lb.size(), 0);
  for (const auto& x : la) {
    bool found = false;
    for (size_t j = 0; j < lb.size() && !found; ++j)
      if (!used[j] && matches(x, lb[j])) used[j] = 1, found = true;
    if (!found) return false;
  }
  return true;
}

nlohmann::json VerifyReport::to_json() const {
  const auto faces = [](const std::vector<IncompleteFace>& list) {
    nlohmann::json inc = nlohmann::json::array();
    for (const IncompleteFace& f : list)
      inc.push_back({{"polygon", f.polygon},
                     {"emitter", f.emitter},
                     {"face", f.face},
                     {"class", face_class_name(f.cls)},
                     {"points", f.points},
                     {"bad_points", f.bad_points},
                     {"point", {f.point.x(), f.point.y(), f.point.z()}},
                     {"stored", f.stored},
                     {"expected", f.expected},
                     {"likely_missing", f.likely_missing},
                     {"worst_relative_error", f.worst_relative_error}});
    return inc;
  };
  nlohmann::json gw = nlohmann::json::array();
  for (const GridWrongFace& g : grid_wrong)
    gw.push_back({{"polygon", g.polygon},
                  {"emitter", g.emitter},
                  {"face", g.face},
                  {"points", g.points},
                  {"wrong_points", g.wrong_points},
                  {"point", {g.point.x(), g.point.y(), g.point.z()}},
                  {"stored", g.stored},
                  {"expected", g.expected},
                  {"worst_relative_error", g.worst_relative_error}});
  nlohmann::json j = {{"faces_checked", faces_checked},
                      {"faces_complete", faces_complete},
                      {"points", points},
                      {"faces_without_backprojection", faces_without_backprojection},
                      {"locate_disagreements", locate_disagreements},
                      {"complete_fraction", faces_checked ? double(faces_complete) / double(faces_checked) : 1.0},
                      {"worst_relative_error", worst_relative_error},
                      {"tolerance", tolerance},
                      {"rounding_floor_points", rounding_floor_points},
                      {"renamed_points", renamed_points},
                      {"renamed_faces", renamed_faces},
                      {"pass", pass()},
                      {"incomplete", faces(incomplete)},
                      {"inaccurate", faces(inaccurate)}};
  if (grid > 0)
    j["grid"] = {{"n", grid},
                 {"points", grid_points},
                 {"wrong_points", grid_wrong_points},
                 {"worst_relative_error", grid_worst_relative_error},
                 {"wrong_faces", gw}};
  return j;
}

double irradiance_error(const RGB& got, const RGB& want, double floor) {
  const double denom = std::max({std::abs(want.mean()), floor, 1e-300});
  const double rel = (got - want).abs().maxCoeff() / denom;
  // NaN compares false with everything: count it as the worst error, or max() and the tolerance
  // test would silently pass it (a NaN floor too, which max() above would drop).
  return std::isnan(rel) || std::isnan(floor) ? std::numeric_limits<double>::infinity() : rel;
}

VerifyReport verify_backprojections(const DiscontinuityMesh& dm, const MeshBackprojections& bps,
                                    const RayTracer& tracer, const VerifyOptions& opt) {
  const Scene& scene = dm.scene();
  const ExplicitBackprojector oracle(scene, tracer);
  const BackprojectionEvaluator eval(scene);
  const auto& recs = dm.receivers();
  std::vector<VerifyReport> per(recs.size());
  // One point P of a face with lists bp against the explicit instance there.
  struct PointCheck {
    BackprojectionInstance got, want;
    std::string got_signature, want_signature;
    double rel = 0;
    bool wrong = false;
    bool on_floor = false;  // judged on the rounding floor (|E| below it)
    bool renamed = false;   // other names, the same region
  };
  auto check = [&](const ReceiverRecord& rec, const FaceBackprojection* bp, const Vec3& P, BpScratch& scratch) {
    const Emitter& em = scene.emitters[rec.emitter];
    double size = 0;
    for (const Vec3& v : em.vertices) size = std::max(size, (v - em.vertices[0]).norm());
    const double eps = 1e-9 * size;
    PointCheck c;
    c.want = oracle.compute(rec.emitter, P);
    double rounding = 0;  // F's rounding scale (geometry/irradiance.h)
    const RGB e_want = irradiance(c.want, em, P, rec.normal, &rounding);
    c.got.emitter = rec.emitter;
    RGB e_got = RGB::Zero();
    double got_rounding = 0;  // the same scale over the lists' instance at P
    if (bp) {
      c.got = eval.instance(*bp, P);
      e_got = eval.irradiance(*bp, P, rec.normal, scratch);
      (void)irradiance(c.got, em, P, rec.normal, &got_rounding);
    }
    // Where the receiver's plane cuts the emitter, the edge terms of Eq. 1 cancel to F (a sliver
    // of the emitter above the horizon): both evaluations there are rounding, judged on its
    // absolute scale; elsewhere it is far below the tolerance (docs/ARCHITECTURE.md, Verifier).
    // The larger of the two instances' scales: lists whose region is degenerate at P (the same
    // region as an empty explicit instance) still evaluate to a rounding residue.
    const double floor = eq1_rounding_floor(opt.tolerance) * em.radiance.maxCoeff() * std::max(rounding, got_rounding);
    c.rel = irradiance_error(e_got, e_want, floor);
    c.on_floor = floor > std::abs(e_want.mean());
    c.got_signature = c.got.signature(), c.want_signature = c.want.signature();
    const bool renamed = bp && c.got_signature != c.want_signature;
    c.wrong = !bp || (renamed && !same_visible_region(c.got, c.want, eps));
    c.renamed = renamed && !c.wrong;
    return c;
  };
  // The N x N grid over the receiver's outline box: cell centres strictly inside a bounded face.
  auto run_grid = [&](size_t ri) {
    const ReceiverRecord& rec = recs[ri];
    const ReceiverMesh& m = *rec.mesh;
    VerifyReport& R = per[ri];
    BpScratch scratch;
    LocateScratch ls;
    Box2 box;
    for (const Vec2& q : m.outline()) box.extend(q);
    std::vector<GridWrongFace> wrong(size_t(m.num_faces()));
    FaceHandle hint;
    for (int iy = 0; iy < opt.grid; ++iy)
      for (int ix = 0; ix < opt.grid; ++ix) {
        const Vec2 q(box.lo.x() + (ix + 0.5) / opt.grid * (box.hi.x() - box.lo.x()),
                     box.lo.y() + (iy + 0.5) / opt.grid * (box.hi.y() - box.lo.y()));
        const LocateResult r = m.locate(q, hint, ls);
        if (r.kind != LocateResult::Kind::Face || r.face == m.unbounded_face()) continue;
        hint = r.face;
        const FaceBackprojection* bp = bps.of(m, r.face);
        const Vec3 P = m.frame().to_3d(q);
        const PointCheck c = check(rec, bp, P, scratch);
        ++R.grid_points;
        R.rounding_floor_points += c.on_floor;
        R.grid_worst_relative_error = std::max(R.grid_worst_relative_error, c.rel);
        GridWrongFace& g = wrong[size_t(r.face.i)];
        ++g.points;
        g.worst_relative_error = std::max(g.worst_relative_error, c.rel);
        if (!c.wrong) continue;
        ++R.grid_wrong_points;
        if (g.wrong_points++ == 0)
          g.point = P, g.stored = bp ? c.got_signature : "(no backprojection)", g.expected = c.want_signature;
      }
    for (int fi = 1; fi < m.num_faces(); ++fi)
      if (wrong[size_t(fi)].wrong_points > 0) {
        GridWrongFace g = std::move(wrong[size_t(fi)]);
        g.polygon = rec.polygon, g.emitter = rec.emitter, g.face = fi;
        R.grid_wrong.push_back(std::move(g));
      }
  };
  auto run = [&](size_t ri) {
    const ReceiverRecord& rec = recs[ri];
    const ReceiverMesh& m = *rec.mesh;
    VerifyReport& R = per[ri];
    BpScratch scratch;
    for (int fi = 1; fi < m.num_faces(); ++fi) {
      const FaceHandle f(fi);
      ++R.faces_checked;
      const FaceBackprojection* bp = bps.of(m, f);
      // Sample points strictly inside the face.
      std::vector<Vec2> pts{m.interior_point(f)};
      Box2 box;
      const auto loops = m.boundary_polylines(f, 16);
      for (const auto& pl : loops)
        for (const Vec2& q : pl) box.extend(q);
      // Crossing number over the face's boundary loops (outer and holes): an independent check
      // of point location.
      auto inside = [&](const Vec2& q) { return point_in_loops(loops, q) == PolygonSide::Inside; };
      Pcg32 rng(opt.seed, uint64_t(ri) * 1000003u + uint64_t(fi));
      for (int tries = 0; int(pts.size()) < opt.points_per_face && tries < 64 * opt.points_per_face; ++tries) {
        const Vec2 q(box.lo.x() + rng.uniform() * (box.hi.x() - box.lo.x()),
                     box.lo.y() + rng.uniform() * (box.hi.y() - box.lo.y()));
        const LocateResult r = m.locate(q, f);
        const bool located = r.kind == LocateResult::Kind::Face && r.face == f;
        if (located != inside(q)) ++R.locate_disagreements;
        if (located && inside(q)) pts.push_back(q);
      }
      if (int(pts.size()) > opt.points_per_face) pts.resize(size_t(std::max(1, opt.points_per_face)));
      IncompleteFace bad;
      bad.polygon = rec.polygon, bad.emitter = rec.emitter, bad.face = fi, bad.cls = m.face_class(f);
      struct {
        Vec3 point;
        std::string stored, expected;
      } worst{};               // where the irradiance differs most
      std::string first_want;  // the explicit signature at the first point
      bool uniform = true;     // ... and the same at every point
      bool renamed = false;    // some point's instance differs from the lists by names only
      for (const Vec2& q2 : pts) {
        const Vec3 P = m.frame().to_3d(q2);
        ++R.points;
        ++bad.points;
        const PointCheck c = check(rec, bp, P, scratch);
        R.rounding_floor_points += c.on_floor;
        R.renamed_points += c.renamed;
        renamed = renamed || c.renamed;
        R.worst_relative_error = std::max(R.worst_relative_error, c.rel);
        if (c.rel > bad.worst_relative_error) {
          bad.worst_relative_error = c.rel;
          worst = {P, c.got_signature, c.want_signature};
        }
        if (first_want.empty())
          first_want = c.want_signature;
        else
          uniform = uniform && c.want_signature == first_want;
        if (c.wrong && bad.bad_points++ == 0) {
          bad.point = P, bad.stored = bp ? c.got_signature : "(no backprojection)", bad.expected = c.want_signature;
          bad.likely_missing = bp ? guess_missing(scene, c.got, c.want) : "no backprojection computed";
        }
      }
      // The explicit instance the same at every checked point: nothing changes inside the face, so
      // no event is missing there; its lists themselves are wrong.
      if (bp && bad.bad_points > 0 && uniform && bad.points > 1) bad.likely_missing = kWrongListsLabel;
      if (!bp) ++R.faces_without_backprojection;
      R.renamed_faces += renamed;
      if (bad.bad_points == 0) {
        ++R.faces_complete;
        // Complete (its backprojection is the explicit one at every point) but its lists' Eq. 1
        // misses the explicit instance's: an evaluation error, not a missing event.
        if (bad.worst_relative_error > opt.tolerance) {
          bad.point = worst.point, bad.stored = worst.stored, bad.expected = worst.expected;
          bad.likely_missing = kInaccurateLabel;
          R.inaccurate.push_back(bad);
        }
      } else {
        R.incomplete.push_back(bad);
      }
    }
  };
  tbb::task_arena arena(opt.threads > 0 ? opt.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, recs.size(), 1), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t i = r.begin(); i < r.end(); ++i) {
        if (opt.polygon >= 0 && recs[i].polygon != opt.polygon) continue;
        run(i);
        if (opt.grid > 0) run_grid(i);
      }
    });
  });
  VerifyReport out;
  out.tolerance = opt.tolerance;
  out.grid = std::max(0, opt.grid);
  for (VerifyReport& r : per) {
    out.faces_checked += r.faces_checked, out.faces_complete += r.faces_complete, out.points += r.points;
    out.faces_without_backprojection += r.faces_without_backprojection;
    out.locate_disagreements += r.locate_disagreements;
    out.rounding_floor_points += r.rounding_floor_points;
    out.renamed_points += r.renamed_points, out.renamed_faces += r.renamed_faces;
    out.worst_relative_error = std::max(out.worst_relative_error, r.worst_relative_error);
    for (auto& f : r.incomplete) out.incomplete.push_back(std::move(f));
    for (auto& f : r.inaccurate) out.inaccurate.push_back(std::move(f));
    out.grid_points += r.grid_points, out.grid_wrong_points += r.grid_wrong_points;
    out.grid_worst_relative_error = std::max(out.grid_worst_relative_error, r.grid_worst_relative_error);
    for (auto& g : r.grid_wrong) out.grid_wrong.push_back(std::move(g));
  }
  return out;
}

}  // namespace penumbra
