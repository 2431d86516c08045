// Curved edges of the receiver mesh (§3.1 "Augmenting the mesh to include curved edges", §3.3):
// conic arcs of ellipses, parabolas and hyperbolas crossing segments and each other. Face areas
// are compared with closed forms (elliptic sectors by Green's theorem on the parametric ellipse,
// parabolic and hyperbolic segments) to 1e-9 relative; point location is compared with a dense
// polyline reference.
#include <gtest/gtest.h>

#include <random>

#include "mesh/conic.h"
#include "mesh/curve.h"
#include "mesh/receiver_mesh.h"

using namespace penumbra;

namespace {

std::vector<Vec2> square(double lo = 0, double hi = 1) {
  return {Vec2(lo, lo), Vec2(hi, lo), Vec2(hi, hi), Vec2(lo, hi)};
}
ReceiverMesh::Options checked() {
  ReceiverMesh::Options o;
  o.validate_each_insert = true;
  return o;
}
Generator gen(int s, SurfaceType t = SurfaceType::EEE) {
  Generator g;
  g.type = t;
  g.surface = s;
  return g;
}

// A rotated ellipse with its parameterization p(t) = c + R (a cos t, b sin t).
struct Ell {
  Vec2 c;
  double a, b, ang;
  Vec2 at(double t) const {
    const Vec2 u(a * std::cos(t), b * std::sin(t));
    return c + Vec2(std::cos(ang) * u.x() - std::sin(ang) * u.y(), std::sin(ang) * u.x() + std::cos(ang) * u.y());
  }
  Conic conic() const { return Conic::ellipse(c, a, b, ang); }
  double F(const Vec2& p) const {  // < 0 inside
    const Vec2 d = p - c;
    const double x = std::cos(ang) * d.x() + std::sin(ang) * d.y(), y = -std::sin(ang) * d.x() + std::cos(ang) * d.y();
    return x * x / (a * a) + y * y / (b * b) - 1;
  }
  // (1/2) integral of (x dy - y dx) along the ellipse from t0 to t1 (counter-clockwise): exact.
  double green(double t0, double t1) const {
    const Vec2 d = at(t1) - at(t0);
    return 0.5 * (a * b * (t1 - t0) + (c.x() * d.y() - c.y() * d.x()));
  }
  double area() const { return M_PI * a * b; }
};

// Parameters t in [0, 2pi) where the ellipse meets the zero set of g (bracketing + bisection on
// a fine sampling: independent of the mesh's algebra).
template <class G>
std::vector<double> crossings(const Ell& e, G&& g) {
  std::vector<double> r;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    double t0 = 2 * M_PI * i / n, t1 = 2 * M_PI * (i + 1) / n;
    double f0 = g(e.at(t0)), f1 = g(e.at(t1));
    if ((f0 < 0) == (f1 < 0)) continue;
    for (int k = 0; k < 100; ++k) {
      const double tm = 0.5 * (t0 + t1), fm = g(e.at(tm));
      if ((fm < 0) == (f0 < 0)) {
        t0 = tm;
        f0 = fm;
      } else {
        t1 = tm;
      }
    }
    r.push_back(0.5 * (t0 + t1));
  }
  return r;
}

void insert_conic(ReceiverMesh& m, const Conic& q, const Vec2& lo, const Vec2& hi, int surface) {
  for (const Curve& arc : x_monotone_arcs(q, lo, hi)) m.insert(arc, gen(surface));
}

std::vector<double> bounded_areas(const ReceiverMesh& m) {
  std::vector<double> a;
  for (int f = 1; f < m.num_faces(); ++f) a.push_back(m.area(FaceHandle(f)));
  std::sort(a.begin(), a.end());
  return a;
}

void expect_areas(const ReceiverMesh& m, std::vector<double> ref, double rel = 1e-9) {
  std::sort(ref.begin(), ref.end());
  const std::vector<double> got = bounded_areas(m);
  ASSERT_EQ(got.size(), ref.size());
  for (size_t i = 0; i < ref.size(); ++i) EXPECT_NEAR(got[i], ref[i], rel * std::abs(ref[i])) << "face " << i;
}

// Polygon area of the receiver square on the positive side of n.p > k (Sutherland-Hodgman).
double clipped_square_area(const Vec2& n, double k) {
  const std::vector<Vec2> sq = square();
  std::vector<Vec2> out;
  for (size_t i = 0; i < sq.size(); ++i) {
    const Vec2 &p = sq[i], &q = sq[(i + 1) % sq.size()];
    const double fp = n.dot(p) - k, fq = n.dot(q) - k;
    if (fp > 0) out.push_back(p);
    if ((fp > 0) != (fq > 0)) out.push_back(p + fp / (fp - fq) * (q - p));
  }
  double a = 0;
  for (size_t i = 0; i < out.size(); ++i)
    a += 0.5 * (out[i].x() * out[(i + 1) % out.size()].y() - out[(i + 1) % out.size()].x() * out[i].y());
  return a;
}

}  // namespace

TEST(ConicArcs, YOnBranchesAndTransform) {
  const Conic q = Conic::ellipse(Vec2(0.5, 0.5), 0.3, 0.2, 0.0);
  double y;
  ASSERT_TRUE(q.y_at(0.5, 1, &y));
  EXPECT_NEAR(std::abs(y - 0.5), 0.2, 1e-15);
  double y2;
  ASSERT_TRUE(q.y_at(0.5, -1, &y2));
  EXPECT_NEAR(y + y2, 1.0, 1e-15);
  const Ell e{Vec2(0.4, 0.6), 0.3, 0.1, 0.7};
  for (double t : {0.0, 1.0, 2.5, 4.0}) EXPECT_NEAR(e.conic().normalized().eval(e.at(t)), 0.0, 1e-14);
}

TEST(ConicArcs, XMonotoneSplitOfRotatedEllipse) {
  const Ell e{Vec2(0.5, 0.5), 0.35, 0.15, 0.6};
  const std::vector<Curve> arcs = x_monotone_arcs(e.conic(), Vec2(0, 0), Vec2(1, 1));
  ASSERT_EQ(arcs.size(), 2u);
  // The two arcs share both end points exactly (vertical tangents).
  EXPECT_TRUE((arcs[0].source() == arcs[1].source() && arcs[0].target() == arcs[1].target()));
  for (const Curve& c : arcs)
    for (double u = 0; u <= 1.0; u += 0.05) EXPECT_NEAR(e.F(c.point_at(u)), 0.0, 1e-9);
  // Clipped by a box: more arcs, all inside the box's x-range.
  const std::vector<Curve> cl = x_monotone_arcs(e.conic(), Vec2(0.3, 0.0), Vec2(0.7, 0.55));
  EXPECT_GE(cl.size(), 2u);
  for (const Curve& c : cl) {
    EXPECT_GE(c.xmin(), 0.3);
    EXPECT_LE(c.xmax(), 0.7);
    EXPECT_LE(c.midpoint().y(), 0.55 + 1e-12);
  }
}

TEST(ConicArcs, DirectIntersections) {
  const Conic circle{1, 0, 1, 0, 0, -1};
  const std::vector<Curve> arcs = x_monotone_arcs(circle, Vec2(-2, -2), Vec2(2, 2));
  ASSERT_EQ(arcs.size(), 2u);
  const Curve& upper = arcs[0].midpoint().y() > 0 ? arcs[0] : arcs[1];
  std::vector<CurveHit> hits;
  intersect(Curve::segment(Vec2(-2, 0.5), Vec2(2, 0.5)), upper, hits);
  ASSERT_EQ(hits.size(), 2u);
  for (const auto& h : hits) EXPECT_NEAR(std::abs(h.p.x()), std::sqrt(3.0) / 2, 1e-15);
  // Arc-arc: unit circle and the circle of radius 1 about (1, 0) meet at (1/2, +-sqrt(3)/2).
  const Conic c2{1, 0, 1, -2, 0, 0};
  hits.clear();
  for (const Curve& a2 : x_monotone_arcs(c2, Vec2(-2, -2), Vec2(3, 2))) intersect(upper, a2, hits);
  ASSERT_EQ(hits.size(), 1u);
  EXPECT_NEAR(hits[0].p.x(), 0.5, 1e-15);
  EXPECT_NEAR(hits[0].p.y(), std::sqrt(3.0) / 2, 1e-15);
  // Tangency: the line y = 1 touches the upper arc at (0, 1).
  hits.clear();
  intersect(Curve::segment(Vec2(-2, 1), Vec2(2, 1)), upper, hits);
  ASSERT_GE(hits.size(), 1u);
  EXPECT_NEAR(hits[0].p.x(), 0.0, 1e-7);
}

// Two conics with c = 0 (one y per x; the traces of EEE quadrics on a receiver, as
// builtin:desk gave them): their quadratic-in-y resultant is identically zero, so the crossing
// was missed and the mesh found the new edge's ends in different faces.
TEST(ConicArcs, CrossingOfTwoConicsLinearInY) {
  const Conic q1{0, -1, 0, 0.0427810650888, 0.138047337278, -0.00673313609467};
  const Conic q2{0, 1, 0, -0.0427810650888, -0.0239644970414, 0.000404733727811};
  auto y1 = [&](double x) { return -(q1.d * x + q1.f) / (q1.b * x + q1.e); };
  auto y2 = [&](double x) { return -(q2.d * x + q2.f) / (q2.b * x + q2.e); };
  const Curve a1 = Curve::arc(q1, Vec2(0.064, y1(0.064)), Vec2(0.077, y1(0.077)), 1);
  const Curve a2 = Curve::arc(q2, Vec2(0.068, y2(0.068)), Vec2(0.083, y2(0.083)), 1);
  // Independent root: bisection on y1 - y2 over the common x-range (it changes sign once).
  double lo = 0.068, hi = 0.077;
  ASSERT_LT((y1(lo) - y2(lo)) * (y1(hi) - y2(hi)), 0);
  for (int i = 0; i < 200; ++i) {
    const double m = 0.5 * (lo + hi);
    ((y1(m) - y2(m)) * (y1(lo) - y2(lo)) > 0 ? lo : hi) = m;
  }
  std::vector<CurveHit> hits;
  intersect(a1, a2, hits);
  ASSERT_EQ(hits.size(), 1u);
  EXPECT_NEAR(hits[0].p.x(), lo, 1e-12);
  EXPECT_NEAR(hits[0].p.y(), y1(lo), 1e-12);
  // In a mesh: both inserted, the second crossing the first.
  ReceiverMesh m({Vec2(0.05, 0.04), Vec2(0.1, 0.04), Vec2(0.1, 0.07), Vec2(0.05, 0.07)});
  Generator g;
  g.type = SurfaceType::EeEE;
  g.surface = 1;
  m.insert(a1, g);
  g.surface = 2;
  m.insert(a2, g);
  EXPECT_EQ(m.validate(), "");
  EXPECT_EQ(m.num_vertices(), 4 + 4 + 1);
}

TEST(ConicArcs, EllipseInsideReceiver) {
  ReceiverMesh m(square(), checked());
  const Ell e{Vec2(0.45, 0.55), 0.3, 0.12, 0.4};
  insert_conic(m, e.conic(), Vec2(0, 0), Vec2(1, 1), 1);
  EXPECT_EQ(m.validate(), "");
  EXPECT_EQ(m.num_faces(), 3);
  expect_areas(m, {e.area(), 1 - e.area()}, 1e-12);
  const FaceHandle in = m.locate(e.c).face;
  EXPECT_EQ(m.holes(FaceHandle(1)).size(), 1u);
  EXPECT_NEAR(m.area(in), e.area(), 1e-12 * e.area());
  EXPECT_EQ(m.locate(m.interior_point(in)).face, in);
}

TEST(ConicArcs, EllipsesCutByChords) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(0, 1);
  for (int k = 0; k < 40; ++k) {
    const Ell e{Vec2(0.35 + 0.3 * U(rng), 0.35 + 0.3 * U(rng)), 0.1 + 0.2 * U(rng), 0.05 + 0.2 * U(rng), 3 * U(rng)};
    // A full line through the ellipse: n.p = k with |k - n.c| small enough to cut it.
    const double phi = M_PI * U(rng);
    const Vec2 n(std::cos(phi), std::sin(phi));
    const double kk = n.dot(e.c) + 0.8 * (U(rng) - 0.5) * std::min(e.a, e.b);
    const Vec2 d(-n.y(), n.x()), p0 = kk * n;
    ReceiverMesh m(square(), checked());
    insert_conic(m, e.conic(), Vec2(0, 0), Vec2(1, 1), 1);
    m.insert(Curve::segment(p0 - 3 * d, p0 + 3 * d), gen(2, SurfaceType::EmitterVertexEdge));
    ASSERT_EQ(m.validate(), "");
    const std::vector<double> t = crossings(e, [&](const Vec2& p) { return n.dot(p) - kk; });
    ASSERT_EQ(t.size(), 2u);
    // The ellipse part on the positive side: its arc plus the chord back (Green's theorem).
    double t0 = t[0], t1 = t[1];
    if (n.dot(e.at(0.5 * (t0 + t1))) - kk < 0) {
      std::swap(t0, t1);
      t1 += 2 * M_PI;
    }
    const Vec2 A = e.at(t0), B = e.at(t1);
    const double pos = e.green(t0, t1) + 0.5 * (B.x() * A.y() - A.x() * B.y());
    const double sq_pos = clipped_square_area(n, kk);
    expect_areas(m, {pos, e.area() - pos, sq_pos - pos, 1 - sq_pos - (e.area() - pos)});
  }
}

TEST(ConicArcs, TwoEllipsesCrossing) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(0, 1);
  int tested = 0;
  for (int k = 0; k < 200 && tested < 40; ++k) {
    const bool circles = k % 3 == 0;
    Ell e1{Vec2(0.3 + 0.4 * U(rng), 0.3 + 0.4 * U(rng)), 0.1 + 0.15 * U(rng), 0, 3 * U(rng)};
    e1.b = circles ? e1.a : 0.05 + 0.15 * U(rng);
    Ell e2{e1.c + 0.2 * Vec2(U(rng) - 0.5, U(rng) - 0.5), 0.1 + 0.15 * U(rng), 0, 3 * U(rng)};
    e2.b = circles ? e2.a : 0.05 + 0.15 * U(rng);
    const std::vector<double> t1 = crossings(e1, [&](const Vec2& p) { return e2.F(p); });
    const std::vector<double> t2 = crossings(e2, [&](const Vec2& p) { return e1.F(p); });
    if (t1.size() != 2 || t2.size() != 2) continue;  // keep to two crossing points
    bool inside_box = true;
    for (double t = 0; t < 6.3; t += 0.1)
      inside_box = inside_box && e1.at(t).minCoeff() > 0.01 && e1.at(t).maxCoeff() < 0.99 &&
                   e2.at(t).minCoeff() > 0.01 && e2.at(t).maxCoeff() < 0.99;
    if (!inside_box) continue;
    ++tested;
    ReceiverMesh m(square(), checked());
    insert_conic(m, e1.conic(), Vec2(0, 0), Vec2(1, 1), 1);
    insert_conic(m, e2.conic(), Vec2(0, 0), Vec2(1, 1), 2);
    ASSERT_EQ(m.validate(), "") << "case " << k;
    // Lens = arc of e1 inside e2 + arc of e2 inside e1, both counter-clockwise.
    auto inner_arc = [](const Ell& e, const std::vector<double>& t, const Ell& other) {
      double a = t[0], b = t[1];
      if (other.F(e.at(0.5 * (a + b))) > 0) {
        std::swap(a, b);
        b += 2 * M_PI;
      }
      return e.green(a, b);
    };
    const double lens = inner_arc(e1, t1, e2) + inner_arc(e2, t2, e1);
    expect_areas(m, {lens, e1.area() - lens, e2.area() - lens, 1 - e1.area() - e2.area() + lens});
    EXPECT_EQ(m.num_vertices(), 4 + 2 + 2 + 2 - (circles ? 0 : 0)) << "case " << k;
  }
  EXPECT_GE(tested, 20);
}

TEST(ConicArcs, ParabolaAndLine) {
  // y = x^2 (c = 0: one y per x) below the line y = h: area (4/3) h^(3/2).
  const double h = 0.5;
  std::vector<Vec2> rcv{Vec2(-1, -0.1), Vec2(1, -0.1), Vec2(1, 1.1), Vec2(-1, 1.1)};
  ReceiverMesh m(rcv, checked());
  const Conic parabola{1, 0, 0, 0, -1, 0};
  insert_conic(m, parabola, Vec2(-1, -0.1), Vec2(1, 1.1), 1);
  m.insert(Curve::segment(Vec2(-1, h), Vec2(1, h)), gen(2, SurfaceType::EmitterVertexEdge));
  EXPECT_EQ(m.validate(), "");
  const double sh = std::sqrt(h), seg = 4.0 / 3.0 * h * sh;
  const double above_inside = 2.2 - 2 * (h * sh + (1 - h * sh) / 3);  // y > max(x^2, h)
  const double side = (1 - h * sh) / 3 - h * (1 - sh);                // x^2 > y > h, one side
  const double below = 2.4 - seg - above_inside - 2 * side;
  expect_areas(m, {seg, above_inside, side, side, below});
}

TEST(ConicArcs, HyperbolaBranches) {
  {  // y = 1/x (c = 0): area under it over [1, 2] is ln 2.
    ReceiverMesh m(square(0, 3), checked());
    const Conic hyp{0, 1, 0, 0, 0, -1};
    insert_conic(m, hyp, Vec2(0, 0), Vec2(3, 3), 1);
    m.insert(Curve::segment(Vec2(1, 0), Vec2(1, 3)), gen(2, SurfaceType::EmitterVertexEdge));
    m.insert(Curve::segment(Vec2(2, 0), Vec2(2, 3)), gen(3, SurfaceType::EmitterVertexEdge));
    EXPECT_EQ(m.validate(), "");
    const FaceHandle f = m.locate(Vec2(1.5, 0.2)).face;
    EXPECT_NEAR(m.area(f), std::log(2.0), 1e-12);
    double total = 0;
    for (int k = 1; k < m.num_faces(); ++k) total += m.area(FaceHandle(k));
    EXPECT_NEAR(total, 9.0, 1e-12);
  }
  {  // x^2 - y^2 = 1 rotated by 30 degrees (both branches, c != 0), cut by the rotated line
     // x = 2: area 2 sqrt(3) - asinh(sqrt(3)); the other branch stays whole.
    const double ang = M_PI / 6;
    const Vec2 t(5, 5);
    const Conic hyp = Conic{1, 0, -1, 0, 0, -1}.transformed(ang, t);
    auto R = [&](const Vec2& p) -> Vec2 {
      return Vec2(std::cos(ang) * p.x() - std::sin(ang) * p.y(), std::sin(ang) * p.x() + std::cos(ang) * p.y()) + t;
    };
    ReceiverMesh m(square(0, 10), checked());
    insert_conic(m, hyp, Vec2(0, 0), Vec2(10, 10), 1);
    m.insert(Curve::segment(R(Vec2(2, -3)), R(Vec2(2, 3))), gen(2, SurfaceType::EmitterVertexEdge));
    EXPECT_EQ(m.validate(), "");
    const FaceHandle f = m.locate(R(Vec2(1.5, 0))).face;
    EXPECT_NEAR(m.area(f), 2 * std::sqrt(3.0) - std::asinh(std::sqrt(3.0)), 1e-9 * m.area(f));
    double total = 0;
    for (int k = 1; k < m.num_faces(); ++k) total += m.area(FaceHandle(k));
    EXPECT_NEAR(total, 100.0, 1e-10);
  }
}

// Point location in a mesh with ellipses, a hyperbola and segments agrees with a dense polyline
// reference (winding numbers of each face's boundary sampled at 4096 points per arc).
TEST(ConicArcs, PointLocationMatchesDensePolyline) {
  ReceiverMesh m(square(), checked());
  insert_conic(m, Ell{Vec2(0.4, 0.5), 0.3, 0.15, 0.3}.conic(), Vec2(0, 0), Vec2(1, 1), 1);
  insert_conic(m, Ell{Vec2(0.6, 0.45), 0.2, 0.25, -0.5}.conic(), Vec2(0, 0), Vec2(1, 1), 2);
  insert_conic(m, Conic{0, 1, 0, -0.5, -0.5, 0.2}, Vec2(0, 0), Vec2(1, 1), 3);  // (x-.5)(y-.5) = .05
  m.insert(Curve::segment(Vec2(0.05, 0.1), Vec2(0.95, 0.8)), gen(4, SurfaceType::EmitterVertexEdge));
  m.insert(Curve::segment(Vec2(0.2, 0.95), Vec2(0.7, 0.05)), gen(5, SurfaceType::EmitterVertexEdge));
  ASSERT_EQ(m.validate(), "");
  std::vector<std::vector<std::vector<Vec2>>> polys(m.num_faces());
  for (int f = 1; f < m.num_faces(); ++f) polys[f] = m.boundary_polylines(FaceHandle(f), 4096);
  auto wind = [](const std::vector<Vec2>& pl, const Vec2& p) {
    int w = 0;
    for (size_t i = 0; i < pl.size(); ++i) {
      const Vec2 &a = pl[i], &b = pl[(i + 1) % pl.size()];
      const double cr = (b.x() - a.x()) * (p.y() - a.y()) - (p.x() - a.x()) * (b.y() - a.y());
      if (a.y() <= p.y() && b.y() > p.y() && cr > 0) ++w;
      if (a.y() > p.y() && b.y() <= p.y() && cr < 0) --w;
    }
    return w;
  };
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(0, 1);
  int checked_pts = 0;
  FaceHandle prev;
  for (int i = 0; i < 3000; ++i) {
    const Vec2 p(U(rng), U(rng));
    bool near = false;
    for (int e = 0; e < m.num_edges() && !near; ++e) near = m.curve(EdgeHandle(e)).distance(p, nullptr) < 1e-5;
    if (near) continue;
    int ref = 0, count = 0;
    for (int f = 1; f < m.num_faces(); ++f) {
      bool in = wind(polys[f][0], p) != 0;
      for (size_t h = 1; h < polys[f].size() && in; ++h) in = wind(polys[f][h], p) == 0;
      if (in) {
        ref = f;
        ++count;
      }
    }
    ASSERT_EQ(count, 1) << "reference ambiguous at " << p.transpose();
    const LocateResult r = m.locate(p, prev);  // coherent queries walk from the previous face
    ASSERT_EQ(r.kind, LocateResult::Kind::Face);
    EXPECT_EQ(r.face.i, ref) << "at " << p.transpose();
    prev = r.face;
    ++checked_pts;
  }
  EXPECT_GT(checked_pts, 2500);
  for (int f = 1; f < m.num_faces(); ++f) EXPECT_EQ(m.locate(m.interior_point(FaceHandle(f))).face, FaceHandle(f));
}

// Thin curved faces: two circles almost coincident leave crescents of width ~1e-4; the interior
// point must still be strictly inside.
TEST(ConicArcs, InteriorPointOfThinCrescents) {
  ReceiverMesh m(square(), checked());
  const Ell a{Vec2(0.5, 0.5), 0.3, 0.3, 0}, b{Vec2(0.5001, 0.5), 0.3, 0.3, 0};
  insert_conic(m, a.conic(), Vec2(0, 0), Vec2(1, 1), 1);
  insert_conic(m, b.conic(), Vec2(0, 0), Vec2(1, 1), 2);
  ASSERT_EQ(m.validate(), "");
  ASSERT_EQ(m.num_faces(), 5);
  for (int f = 1; f < m.num_faces(); ++f) {
    const Vec2 p = m.interior_point(FaceHandle(f));
    const LocateResult r = m.locate(p);
    ASSERT_EQ(r.kind, LocateResult::Kind::Face);
    EXPECT_EQ(r.face, FaceHandle(f));
    EXPECT_GT(m.area(FaceHandle(f)), 0);
  }
}

// Co-conic overlaps: the same ellipse inserted again in pieces with other end points merges into
// the existing arcs (their generator lists grow), splitting them where the new pieces end.
TEST(ConicArcs, CoConicOverlapsMerge) {
  ReceiverMesh m(square(), checked());
  const Ell e{Vec2(0.5, 0.5), 0.3, 0.2, 0.5};
  insert_conic(m, e.conic(), Vec2(0, 0), Vec2(1, 1), 1);
  const int v0 = m.num_vertices(), f0 = m.num_faces();
  insert_conic(m, e.conic(), Vec2(0.4, 0.0), Vec2(0.7, 1.0), 2);  // the parts with 0.4 <= x <= 0.7
  EXPECT_EQ(m.validate(), "");
  EXPECT_EQ(m.num_faces(), f0);
  EXPECT_EQ(m.num_vertices(), v0 + 4);  // two new split points on each of the two arcs
  int doubled = 0;
  for (int k = 0; k < m.num_edges(); ++k)
    if (m.generators(EdgeHandle(k)).size() == 2) {
      ++doubled;
      EXPECT_GE(m.curve(EdgeHandle(k)).xmin(), 0.4 - 1e-12);
      EXPECT_LE(m.curve(EdgeHandle(k)).xmax(), 0.7 + 1e-12);
    }
  EXPECT_EQ(doubled, 2);
  expect_areas(m, {e.area(), 1 - e.area()}, 1e-12);
}

// A segment through the ellipse's x-extreme vertex (a vertical tangent) and one tangent to it.
TEST(ConicArcs, SegmentsThroughAndTangentAtVerticalTangent) {
  ReceiverMesh m(square(), checked());
  const Ell e{Vec2(0.5, 0.5), 0.3, 0.2, 0.0};
  insert_conic(m, e.conic(), Vec2(0, 0), Vec2(1, 1), 1);
  m.insert(Curve::segment(Vec2(0.0, 0.5), Vec2(1.0, 0.5)), gen(2, SurfaceType::EmitterVertexEdge));  // through both
  m.insert(Curve::segment(Vec2(0.8, 0.1), Vec2(0.8, 0.9)),
           gen(3, SurfaceType::EmitterVertexEdge));  // tangent at (0.8, .5)
  EXPECT_EQ(m.validate(), "");
  // The tangent segment touches the ellipse only at (0.8, 0.5): two dangly edges there.
  expect_areas(m, {e.area() / 2, e.area() / 2, 0.5 - e.area() / 2, 0.5 - e.area() / 2}, 1e-12);
  const LocateResult v = m.locate(Vec2(0.8, 0.5));
  ASSERT_EQ(v.kind, LocateResult::Kind::Vertex);
  int degree = 0;
  HalfedgeHandle h = m.out_halfedge(v.vertex);
  do {
    ++degree;
    h = m.next(m.twin(h));
  } while (h != m.out_halfedge(v.vertex));
  EXPECT_EQ(degree, 6);
  EXPECT_EQ(m.num_vertices(), 4 + 2 + 2 + 2);
}

// Degenerate conic configurations, table-driven: tangent line at an interior point of an arc,
// externally and internally tangent circles, a line through both crossings of two circles,
// three circles through one point. Each must validate, its areas must sum to the receiver's,
// and interior points must locate back.
TEST(ConicArcs, DegenerateTangenciesAndConcurrency) {
  struct Case {
    const char* name;
    std::vector<Ell> ells;
    std::vector<std::pair<Vec2, Vec2>> segs;
    std::vector<double> areas;
  };
  const double r = 0.2;
  const double s3 = std::sqrt(3.0);
  const std::vector<Case> cases = {
      {"tangent line at top",
       {{Vec2(0.5, 0.5), r, r, 0}},
       {{Vec2(0, 0.7), Vec2(1, 0.7)}},
       {M_PI * r * r, 0.7 - M_PI * r * r, 0.3}},
      {"tangent line, rotated ellipse", {{Vec2(0.5, 0.5), 0.3, 0.1, 0.7}}, {}, {}},
      {"external tangency",
       {{Vec2(0.3, 0.5), r, r, 0}, {Vec2(0.7, 0.5), r, r, 0}},
       {},
       {M_PI * r * r, M_PI * r * r, 1 - 2 * M_PI * r * r}},
      {"internal tangency",
       {{Vec2(0.5, 0.5), 0.3, 0.3, 0}, {Vec2(0.6, 0.5), r, r, 0}},
       {},
       {M_PI * r * r, M_PI * (0.09 - r * r), 1 - M_PI * 0.09}},
      {"line through both crossings",
       {{Vec2(0.4, 0.5), r, r, 0}, {Vec2(0.6, 0.5), r, r, 0}},
       {{Vec2(0.5, 0), Vec2(0.5, 1)}},
       {}},
      {"three circles through one point",
       {{Vec2(0.5 - r, 0.5), r, r, 0},
        {Vec2(0.5 + r / 2, 0.5 + r * s3 / 2), r, r, 0},
        {Vec2(0.5 + r / 2, 0.5 - r * s3 / 2), r, r, 0}},
       {},
       {}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    ReceiverMesh m(square(), checked());
    std::vector<std::pair<Vec2, Vec2>> segs = c.segs;
    if (std::string(c.name) == "tangent line, rotated ellipse") {
      // The tangent to the ellipse at parameter t0, as a long segment.
      const Ell& e = c.ells[0];
      const double t0 = 1.1;
      const Vec2 p = e.at(t0), d = (e.at(t0 + 1e-6) - e.at(t0 - 1e-6)).normalized();
      segs.push_back({p - 2 * d, p + 2 * d});
    }
    try {
      int s = 1;
      for (const Ell& e : c.ells) insert_conic(m, e.conic(), Vec2(0, 0), Vec2(1, 1), s++);
      for (const auto& [a, b] : segs) m.insert(Curve::segment(a, b), gen(s++, SurfaceType::EmitterVertexEdge));
    } catch (const std::exception& ex) {
      ADD_FAILURE() << ex.what();
      continue;
    }
    ASSERT_EQ(m.validate(), "");
    double total = 0;
    for (int f = 1; f < m.num_faces(); ++f) {
      total += m.area(FaceHandle(f));
      const LocateResult l = m.locate(m.interior_point(FaceHandle(f)));
      EXPECT_EQ(l.kind, LocateResult::Kind::Face);
      EXPECT_EQ(l.face, FaceHandle(f));
    }
    EXPECT_NEAR(total, 1.0, 1e-12);
    if (!c.areas.empty()) expect_areas(m, c.areas, 1e-9);
  }
}

// The arc of an ellipse between two of its points, on the side of a third: traced across the
// vertical tangents, inserted with the chord it must give the elliptic segment's area.
TEST(ConicArcs, ArcBetweenPointsThroughAThird) {
  const Ell e{Vec2(0.5, 0.5), 0.35, 0.2, 0.4};
  const double ta = 0.3, tb = 2.2;
  for (const double tm : {1.2, 4.0}) {  // the short way round and the long way round
    const std::vector<Curve> arcs = conic_arc_between(e.conic(), e.at(ta), e.at(tb), e.at(tm), Vec2(0, 0), Vec2(1, 1));
    ASSERT_FALSE(arcs.empty()) << tm;
    EXPECT_NEAR((arcs.front().source() - e.at(ta)).norm(), 0, 1e-15);
    EXPECT_NEAR((arcs.back().target() - e.at(tb)).norm(), 0, 1e-15);
    for (size_t i = 1; i < arcs.size(); ++i) EXPECT_EQ(arcs[i - 1].target(), arcs[i].source());
    ReceiverMesh m(square(), checked());
    InsertHint h;
    for (const Curve& c : arcs) h = m.insert(c, gen(1), h).hint;
    m.insert(Curve::segment(e.at(tb), e.at(ta)), gen(2, SurfaceType::EmitterVertexEdge), h);
    ASSERT_EQ(m.validate(), "");
    const double t0 = tm < tb ? ta : tb, t1 = tm < tb ? tb : ta + 2 * M_PI;
    const Vec2 A = e.at(t0), B = e.at(t1);
    const double seg = e.green(t0, t1) + 0.5 * (B.x() * A.y() - A.x() * B.y());
    expect_areas(m, {seg, 1 - seg}, 1e-9);
  }
  EXPECT_TRUE(conic_arc_between(e.conic(), Vec2(0, 0), e.at(tb), e.at(1.0), Vec2(0, 0), Vec2(1, 1)).empty());
}
