// Oracle test of the receiver mesh's segment arrangement (§3.1) against CGAL Arrangement_2 with
// the exact-construction kernel (Epeck). Each case: a receiver outline and random segments
// (random, shadow-like closed chains, grid-aligned with collinear overlaps / T-junctions /
// segments through vertices / repeats, non-convex receivers), inserted in random order. After
// every insertion the mesh is validated and every edge's generator list is checked against the
// input segments that contain it; at the end the numbers of vertices, edges and faces and the
// sorted face areas must equal CGAL's. CGAL gets the whole segments plus the outline; edges
// outside the receiver are then removed (and outline edges re-merged where only an outside
// segment had split them), which is exactly the clipping insert() performs.
#include <gtest/gtest.h>

#include <CGAL/Arr_segment_traits_2.h>
#include <CGAL/Arrangement_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <set>

#include "mesh/receiver_mesh.h"

using namespace penumbra;

namespace {

using K = CGAL::Exact_predicates_exact_constructions_kernel;
using Traits = CGAL::Arr_segment_traits_2<K>;
using Arr = CGAL::Arrangement_2<Traits>;

struct Summary {
  long V = 0, E = 0, F = 0;
  std::vector<double> areas;
};

K::Point_2 kp(const Vec2& p) { return K::Point_2(p.x(), p.y()); }

Summary cgal_summary(const std::vector<Vec2>& outline, const std::vector<std::pair<Vec2, Vec2>>& segs) {
  Arr arr;
  std::vector<Traits::Curve_2> curves;
  const int n = int(outline.size());
  CGAL::Polygon_2<K> poly;
  for (const Vec2& p : outline) poly.push_back(kp(p));
  std::set<K::Point_2> corners;
  for (int i = 0; i < n; ++i) {
    curves.emplace_back(kp(outline[i]), kp(outline[(i + 1) % n]));
    corners.insert(kp(outline[i]));
  }
  for (const auto& [a, b] : segs)
    if (kp(a) != kp(b)) curves.emplace_back(kp(a), kp(b));
  CGAL::insert(arr, curves.begin(), curves.end());
  // Remove what lies outside the receiver.
  std::vector<Arr::Halfedge_handle> outside;
  for (auto e = arr.edges_begin(); e != arr.edges_end(); ++e) {
    const K::Point_2 m = CGAL::midpoint(e->source()->point(), e->target()->point());
    if (poly.bounded_side(m) == CGAL::ON_UNBOUNDED_SIDE) outside.push_back(e);
  }
  for (auto h : outside) arr.remove_edge(h);
  // Outline vertices that only an outside segment created: merge the two outline pieces back.
  bool again = true;
  while (again) {
    again = false;
    for (auto v = arr.vertices_begin(); v != arr.vertices_end(); ++v) {
      if (v->degree() != 2 || corners.count(v->point())) continue;
      auto h1 = v->incident_halfedges();
      Arr::Halfedge_handle a = h1, b = std::next(h1);
      const K::Point_2 p = a->source()->point(), q = b->source()->point();
      if (!CGAL::collinear(p, v->point(), q)) continue;
      if (poly.bounded_side(v->point()) != CGAL::ON_BOUNDARY) continue;
      if (poly.bounded_side(CGAL::midpoint(p, v->point())) != CGAL::ON_BOUNDARY) continue;
      // Keep it if an input segment ends here and runs into (or along) the receiver: the point
      // of the segment 2^-20 of its length away from this end (exact) is not outside.
      bool kept = false;
      for (const auto& [sa, sb] : segs) {
        for (int end = 0; end < 2; ++end) {
          const K::Point_2 p0 = kp(end ? sb : sa), p1 = kp(end ? sa : sb);
          if (p0 != v->point()) continue;
          const K::Point_2 near = p0 + (p1 - p0) * K::FT(1.0 / (1 << 20));
          if (poly.bounded_side(near) != CGAL::ON_UNBOUNDED_SIDE) kept = true;
        }
      }
      if (kept) continue;
      arr.merge_edge(a, b->twin(), Traits::Curve_2(p, q));
      again = true;
      break;
    }
  }
  Summary s;
  s.V = long(arr.number_of_vertices());
  s.E = long(arr.number_of_edges());
  s.F = long(arr.number_of_faces());
  for (auto f = arr.faces_begin(); f != arr.faces_end(); ++f) {
    if (f->is_unbounded()) continue;
    K::FT a = 0;
    auto add = [&](Arr::Ccb_halfedge_circulator c) {
      auto c0 = c;
      do {
        a +=
            (c->source()->point().x() * c->target()->point().y() - c->target()->point().x() * c->source()->point().y());
      } while (++c != c0);
    };
    add(f->outer_ccb());
    for (auto h = f->inner_ccbs_begin(); h != f->inner_ccbs_end(); ++h) add(*h);
    s.areas.push_back(CGAL::to_double(a / 2));
  }
  std::sort(s.areas.begin(), s.areas.end());
  return s;
}

Summary mesh_summary(const ReceiverMesh& m) {
  Summary s;
  s.V = m.num_vertices();
  s.E = m.num_edges();
  s.F = m.num_faces();
  for (int f = 1; f < m.num_faces(); ++f) s.areas.push_back(m.area(FaceHandle(f)));
  std::sort(s.areas.begin(), s.areas.end());
  return s;
}

double dist_point_segment(const Vec2& p, const Vec2& a, const Vec2& b) {
  return Curve::segment(a, b).distance(p, nullptr);
}

bool on_outline(const std::vector<Vec2>& o, const Vec2& p, double tol) {
  for (size_t i = 0; i < o.size(); ++i)
    if (dist_point_segment(p, o[i], o[(i + 1) % o.size()]) <= tol) return true;
  return false;
}

// Generator lists: an edge carries exactly the inserted segments containing it (+ the outline).
std::string check_generators(const ReceiverMesh& m, const std::vector<std::pair<Vec2, Vec2>>& segs, int inserted) {
  const double tol = 1e-9;
  for (int e = 0; e < m.num_edges(); ++e) {
    const Curve& c = m.curve(EdgeHandle(e));
    std::set<int> expect, got;
    int boundary = 0;
    for (int i = 0; i < inserted; ++i) {
      const auto& [a, b] = segs[i];
      if (dist_point_segment(c.source(), a, b) <= tol && dist_point_segment(c.target(), a, b) <= tol &&
          dist_point_segment(c.midpoint(), a, b) <= tol)
        expect.insert(i);
    }
    for (const Generator& g : m.generators(EdgeHandle(e))) {
      if (g.type == SurfaceType::PolygonBoundary)
        ++boundary;
      else
        got.insert(g.surface);
    }
    const bool ob = on_outline(m.outline(), c.midpoint(), tol) && on_outline(m.outline(), c.source(), tol) &&
                    on_outline(m.outline(), c.target(), tol);
    if (got != expect || boundary != (ob ? 1 : 0)) {
      std::ostringstream os;
      os << "edge " << e << " generators: got " << got.size() << " segments + " << boundary << " boundary, expected "
         << expect.size() << " + " << ob;
      return os.str();
    }
  }
  return "";
}

std::vector<Vec2> square() { return {Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(0, 1)}; }
std::vector<Vec2> ushape() {
  return {Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(0.7, 1), Vec2(0.7, 0.35), Vec2(0.3, 0.35), Vec2(0.3, 1), Vec2(0, 1)};
}

enum class Kind { Random, Chains, Grid, Degenerate, NonConvex };

struct Case {
  std::vector<Vec2> outline;
  std::vector<std::pair<Vec2, Vec2>> segs;
  std::vector<bool> continues;  // segment i continues the chain of segment i-1 (pass the hint)
};

Case make_case(Kind kind, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  Case c;
  c.outline = kind == Kind::NonConvex ? ushape() : square();
  auto rnd = [&](double lo, double hi) { return Vec2(lo + (hi - lo) * U(rng), lo + (hi - lo) * U(rng)); };
  std::vector<std::vector<std::pair<Vec2, Vec2>>> groups;
  if (kind == Kind::Random || kind == Kind::NonConvex) {
    const int n = 4 + int(rng() % 18);
    for (int i = 0; i < n; ++i) groups.push_back({{rnd(-0.2, 1.2), rnd(-0.2, 1.2)}});
  }
  if (kind == Kind::Chains || kind == Kind::NonConvex) {
    const int np = 1 + int(rng() % 5);
    for (int k = 0; k < np; ++k) {
      const Vec2 ctr = rnd(-0.05, 1.05);
      const double r = 0.05 + 0.35 * U(rng);
      const int nv = 3 + int(rng() % 8);
      std::vector<double> ang;
      for (int i = 0; i < nv; ++i) ang.push_back(2 * M_PI * U(rng));
      std::sort(ang.begin(), ang.end());
      std::vector<Vec2> p;
      for (double a : ang) p.push_back(ctr + r * (0.5 + 0.5 * U(rng)) * Vec2(std::cos(a), std::sin(a)));
      std::vector<std::pair<Vec2, Vec2>> g;
      for (int i = 0; i < nv; ++i) g.push_back({p[i], p[(i + 1) % nv]});
      groups.push_back(g);
    }
  }
  if (kind == Kind::Grid || kind == Kind::Degenerate) {
    const int k = 1 << (1 + rng() % 3);  // 2, 4, 8: dyadic coordinates, exact collinearity
    auto gp = [&]() { return Vec2(double(rng() % (k + 1)) / k, double(rng() % (k + 1)) / k); };
    const int n = 3 + int(rng() % 14);
    std::vector<std::pair<Vec2, Vec2>> all;
    for (int i = 0; i < n; ++i) {
      Vec2 a = gp(), b = gp();
      if (kind == Kind::Degenerate && !all.empty() && rng() % 2) {
        const auto& [s, t] = all[rng() % all.size()];
        switch (rng() % 4) {
          case 0:
            a = s;
            b = t;
            if (rng() % 2) std::swap(a, b);
            break;  // repeated
          case 1:
            a = s + 0.25 * (t - s);
            b = s + 0.75 * (t - s);
            break;  // inner overlap
          case 2:
            a = s + 0.5 * (t - s);
            b = s + 1.5 * (t - s);
            break;  // partial overlap
          case 3:
            a = s + 0.5 * (t - s);
            break;  // T-junction / through
        }
      }
      if (a == b) continue;
      all.push_back({a, b});
      groups.push_back({{a, b}});
    }
    if (kind == Kind::Grid) {  // plus a grid-aligned closed chain
      const double x0 = double(rng() % k) / k, y0 = double(rng() % k) / k, w = 1.0 / k;
      groups.push_back({{Vec2(x0, y0), Vec2(x0 + w, y0)},
                        {Vec2(x0 + w, y0), Vec2(x0 + w, y0 + w)},
                        {Vec2(x0 + w, y0 + w), Vec2(x0, y0 + w)},
                        {Vec2(x0, y0 + w), Vec2(x0, y0)}});
    }
  }
  std::shuffle(groups.begin(), groups.end(), rng);
  for (auto& g : groups) {
    // Chains are inserted edge by edge in chain order (with the hint), sometimes reversed.
    const bool rev = rng() % 4 == 0;
    if (rev) {
      std::reverse(g.begin(), g.end());
      for (auto& s : g) std::swap(s.first, s.second);
    }
    for (size_t i = 0; i < g.size(); ++i) {
      c.segs.push_back(g[i]);
      c.continues.push_back(i > 0);
    }
  }
  return c;
}

void run_cases(Kind kind, int count, unsigned seed0) {
  // MESH_ORACLE_SCALE=k runs k times as many cases (soak testing); the default keeps CI fast.
  if (const char* sc = std::getenv("MESH_ORACLE_SCALE")) count *= std::max(1, std::atoi(sc));
  int failures = 0;
  // MESH_ORACLE_SEED=s reruns the one case with that seed (with MESH_ORACLE_DUMP=1: its data).
  const char* only = std::getenv("MESH_ORACLE_SEED");
  for (int i = 0; i < count && failures < 5; ++i) {
    const unsigned seed = only ? unsigned(std::atoi(only)) : seed0 + unsigned(i);
    if (only && i > 0) break;
    const Case c = make_case(kind, seed);
    ReceiverMesh::Options opt;
    opt.validate_each_insert = false;
    ReceiverMesh m(c.outline, opt);
    std::string err;
    InsertHint hint;
    try {
      for (size_t s = 0; s < c.segs.size() && err.empty(); ++s) {
        Generator g;
        g.type = SurfaceType::EmitterVertexEdge;
        g.surface = int(s);
        const auto r =
            m.insert(Curve::segment(c.segs[s].first, c.segs[s].second), g, c.continues[s] ? hint : InsertHint());
        hint = r.hint;
        err = m.validate();
        if (err.empty()) err = check_generators(m, c.segs, int(s) + 1);
        if (!err.empty()) err = "after segment " + std::to_string(s) + ": " + err;
      }
    } catch (const std::exception& ex) { err = ex.what(); }
    if (err.empty()) {
      const Summary a = mesh_summary(m), b = cgal_summary(c.outline, c.segs);
      if (a.V != b.V || a.E != b.E || a.F != b.F) {
        std::ostringstream os;
        os << "V/E/F " << a.V << "/" << a.E << "/" << a.F << " vs CGAL " << b.V << "/" << b.E << "/" << b.F;
        err = os.str();
      } else {
        for (size_t k = 0; k < a.areas.size(); ++k)
          if (std::abs(a.areas[k] - b.areas[k]) > 1e-12 + 1e-9 * b.areas[k]) {
            err = "face area " + std::to_string(a.areas[k]) + " vs CGAL " + std::to_string(b.areas[k]);
            break;
          }
      }
    }
    if (!err.empty() && std::getenv("MESH_ORACLE_DUMP")) {
      for (const auto& [a, b] : c.segs) std::printf("seg %.17g %.17g  %.17g %.17g\n", a.x(), a.y(), b.x(), b.y());
      for (int v = 0; v < m.num_vertices(); ++v)
        std::printf("v%d %.17g %.17g\n", v, m.point(VertexHandle(v)).x(), m.point(VertexHandle(v)).y());
    }
    if (!err.empty()) {
      ++failures;
      ADD_FAILURE() << "case kind " << int(kind) << " seed " << seed << " (" << c.segs.size() << " segments): " << err;
    }
  }
}

}  // namespace

TEST(MeshOracle, RandomSegments) { run_cases(Kind::Random, 300, 1000); }
TEST(MeshOracle, ShadowChains) { run_cases(Kind::Chains, 300, 2000); }
TEST(MeshOracle, GridAligned) { run_cases(Kind::Grid, 250, 3000); }
TEST(MeshOracle, DegenerateOverlapsTJunctionsRepeats) { run_cases(Kind::Degenerate, 250, 4000); }
TEST(MeshOracle, NonConvexReceiver) { run_cases(Kind::NonConvex, 200, 5000); }

// One large case: hundreds of small scattered / overlapping shadow polygons (many holes in one
// face, grid refinement, hole redistribution through the grid), compared with CGAL at the end.
TEST(MeshOracle, ManyScatteredShadowPolygons) {
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> U(0, 1);
  std::vector<std::pair<Vec2, Vec2>> segs;
  ReceiverMesh::Options opt;
  opt.validate_each_insert = false;
  ReceiverMesh m(square(), opt);
  for (int k = 0; k < 400; ++k) {
    const Vec2 ctr(U(rng), U(rng));
    const double r = 0.005 + 0.03 * U(rng);
    const int nv = 4 + int(rng() % 9);
    std::vector<double> ang;
    for (int i = 0; i < nv; ++i) ang.push_back(2 * M_PI * U(rng));
    std::sort(ang.begin(), ang.end());
    std::vector<Vec2> p;
    for (double a : ang) p.push_back(ctr + r * (0.6 + 0.4 * U(rng)) * Vec2(std::cos(a), std::sin(a)));
    InsertHint h;
    for (int i = 0; i < nv; ++i) {
      Generator g;
      g.type = SurfaceType::EmitterEdgeVertex;
      g.surface = int(segs.size());
      segs.push_back({p[i], p[(i + 1) % nv]});
      h = m.insert(Curve::segment(p[i], p[(i + 1) % nv]), g, h).hint;
    }
    if (k % 100 == 99) { ASSERT_EQ(m.validate(), "") << "after polygon " << k; }
  }
  ASSERT_EQ(check_generators(m, segs, int(segs.size())), "");
  const Summary a = mesh_summary(m), b = cgal_summary(square(), segs);
  EXPECT_EQ(a.V, b.V);
  EXPECT_EQ(a.E, b.E);
  EXPECT_EQ(a.F, b.F);
  ASSERT_EQ(a.areas.size(), b.areas.size());
  for (size_t k = 0; k < a.areas.size(); ++k) EXPECT_NEAR(a.areas[k], b.areas[k], 1e-12 + 1e-9 * b.areas[k]);
  for (int f = 1; f < m.num_faces(); ++f) {
    const Vec2 p = m.interior_point(FaceHandle(f));
    const LocateResult r = m.locate(p);
    ASSERT_EQ(r.kind, LocateResult::Kind::Face);
    EXPECT_EQ(r.face, FaceHandle(f));
  }
  EXPECT_LT(m.stats().average_p(), 3.0);
}
