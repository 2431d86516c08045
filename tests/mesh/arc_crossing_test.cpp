// Arc-arc crossings of the receiver mesh (§3.1, §3.3): the E_eEE and EEE conic arcs of the desk
// scenes, extracted from the insertion sequences on which meshing failed (each sequence shrunk to
// the fewest curves that still failed). The oracle is the crossing of the two conics computed in
// 60-digit arithmetic (mpmath's findroot on the two implicit equations, from the coefficients
// below), and, for the mesh sequences, the mesh's own invariants (validate() after every insertion,
// face areas tiling the receiver, interior points locating back).
#include <gtest/gtest.h>

#include <vector>

#include "geometry/predicates.h"
#include "mesh/receiver_mesh.h"

using namespace penumbra;

namespace {

// Inserts the curves in order, validating after each, then checks the tiling.
void expect_valid_mesh(const std::vector<Vec2>& outline, const std::vector<Curve>& curves) {
  ReceiverMesh::Options opt;
  opt.validate_each_insert = true;
  ReceiverMesh m(outline, opt);
  for (size_t i = 0; i < curves.size(); ++i) {
    Generator g;
    g.type = curves[i].is_arc() ? SurfaceType::EEE : SurfaceType::EmitterVertexEdge;
    g.surface = int(i);
    ASSERT_NO_THROW(m.insert(curves[i], g, m.last_hint())) << "curve " << i;
  }
  double total = 0, outline_area = 0;
  for (size_t i = 0; i < outline.size(); ++i)
    outline_area += 0.5 * cross2(outline[i], outline[(i + 1) % outline.size()]);
  for (FaceHandle f : m.bounded_faces()) total += m.area(f);
  EXPECT_NEAR(total, outline_area, 1e-12 * outline_area);
  for (FaceHandle f : m.bounded_faces()) {
    const LocateResult r = m.locate(m.interior_point(f));
    EXPECT_TRUE(r.kind == LocateResult::Kind::Face && r.face == f) << "face " << f.i;
  }
}

// a and b cross once, transversally, at `exact` (to a thousandth of the snap distance), in
// either order of the arguments.
void expect_one_crossing(const Curve& a, const Curve& b, const Vec2& exact) {
  for (bool swap : {false, true}) {
    std::vector<CurveHit> hits;
    intersect(swap ? a : b, swap ? b : a, hits);
    ASSERT_EQ(hits.size(), 1u) << "swap " << swap;
    EXPECT_LT((hits[0].p - exact).norm(), 1e-12);
    EXPECT_FALSE(hits[0].tangent);
  }
}

// builtin:office-1 (one receiver, --events all): a short E_eEE arc (7.5e-5 long) crossing
// another transversally (slopes 1.03 and -0.34). The resultant's root is 1.6e-10 off, which
// made y1 - y2 at it 2.3e-10, above 1e-6 of the arcs' length: the crossing was dropped.
const Conic kOfficeA{0.011503863863727686, -0.88195661977941919, 0, 1, 0.62883796391002444, -0.71953199923084099};
const Conic kOfficeB{0, 0.0055496654483670489, -0.42547132317704778, -0.0066730284427581688, 1, -0.58748842326115214};

TEST(ArcCrossing, ShortArcsCrossAtAnInexactRoot) {
  const Curve a =
      Curve::arc(kOfficeA, {0.68529826574363462, 1.1799294987280433}, {0.68544416697891963, 1.1800788326336418}, 1);
  const Curve b =
      Curve::arc(kOfficeB, {0.68539762882181088, 1.1800788326336418}, {0.68547246035065879, 1.1800533735728442}, -1);
  const Vec2 exact(0.68543274135080902120, 1.18006708187783450049);
  expect_one_crossing(a, b, exact);
}

TEST(ArcCrossing, OfficeInsertionSequence) {
  expect_valid_mesh(
      {{0, 0}, {1.25, 0}, {1.25, 1.25}, {0, 1.25}},
      {
          Curve::segment({0.74119605249947562, 1.1596380710840937}, {0.74119605249947562, 1.2325932132119024}),
          Curve::segment({0.68529826574363462, 1.1589089643290702}, {0.68529826574363462, 1.17997684319966}),
          Curve::segment({0.67058013361532121, 1.1782742927698484}, {0.78352131008590931, 1.1782742927698484}),
          Curve::segment({0.68539762882181088, 1.1800788326336418}, {0.7944582374383673, 1.1800788326336418}),
          Curve::arc(kOfficeA, {0.68528296074652473, 1.1799139235834251}, {0.69652847031027121, 1.1990588488508456}, 1),
          Curve::arc(Conic{0, 0.83302776193479522, 0.010865656828341754, -1, -0.57761896147207914, 0.67813172234557761},
                     {0.68424617390878506, 1.1788969425695415}, {0.68547246035065745, 1.1800533735728431}, 1),
          Curve::arc(kOfficeB, {0.68539762882181088, 1.1800788326336418}, {0.68547246035065879, 1.1800533735728442},
                     -1),
      });
}

// builtin:2desks-2chairs-src2: an EEE arc of slope ~20 crossing an E_eEE arc; the root's error
// of 2e-9 in x became 4e-8 in y, above 1e-6 of the arcs' length.
const Conic kSrc2A{0, -0.068519264257577497, 0.65592573454317293, 0.055815612846866459, -1, 0.38018051510883999};
const Conic kSrc2B{-0.27341948269592892, -0.063617091683005667, 0.025875402313391124, 1,
                   0.063977517912692322, -0.8910161364618181};

TEST(ArcCrossing, SteepArcCrossesAtAnInexactRoot) {
  const Curve a =
      Curve::arc(kSrc2A, {1.7100102407710394, 0.84180493651622879}, {1.6949576348668081, 0.84462023328265934}, -1);
  const Curve b =
      Curve::arc(kSrc2B, {1.702626737528472, 0.83758089611839814}, {1.7031429932366797, 0.84826458962845619}, -1);
  const Vec2 exact(1.70292750450145653036, 0.84294177435672899260);
  expect_one_crossing(a, b, exact);
}

TEST(ArcCrossing, Src2InsertionSequence) {
  expect_valid_mesh(
      {{0, 0}, {1.75, 0}, {1.75, 1.25}, {0, 1.25}},
      {
          Curve::segment({1.6843952673659897, 0.83991756428652398}, {1.7031429932366797, 0.84826458962845619}),
          Curve::arc(Conic{0, 0.40015812044433036, 0.17816187388096391, -0.33863930610349324, -1, 0.71850869389959671},
                     {1.7026267375284718, 0.83758089611839504}, {1.6843952673659879, 0.83991756428652398}, -1),
          Curve::arc(kSrc2A, {1.7100102407710394, 0.84180493651622879}, {1.6949576348668081, 0.84462023328265934}, -1),
          Curve::arc(Conic{0, -0.61314837824082702, 0.13032871107242031, 0.41608714629735111, 1, -0.76304971288057954},
                     {1.7100102407710391, 0.84180493651622879}, {1.7026267375284712, 0.83758089611839459}, 1),
          Curve::arc(kSrc2B, {1.702626737528472, 0.83758089611839814}, {1.7031429932366797, 0.84826458962845619}, -1),
      });
}

// builtin:desk-chair-src2: two arcs leaving one vertex P (their copies of it 4.4e-16 apart) on
// either side of a segment P-Q, never crossing (60-digit sampling: one lies 3e-5..6.9e-4 below the
// chord, the other up to 6e-4 above it, away from P and Q). At P the arcs' y differ by rounding
// only, so the ends of the common x-range witness no sign: taken as one, it made a crossing 4e-3
// from P out of a root of other branches.
TEST(ArcCrossing, ArcsSharingAnEndDoNotCrossThere) {
  const Vec2 p(0.98596551184380132, 0.71976089088801487);
  const Curve below =
      Curve::arc(Conic{0, 0.1269182153505512, 0.59710325737947145, -0.074926349736612288, -1, 0.39423421128496022}, p,
                 {0.96578168795296282, 0.70681672232990644}, -1);
  const Curve above =
      Curve::arc(Conic{-0.32582704545558794, -0.49509232072799192, 0.11995608242869844, 1, 0.31052415139520545,
                       -0.6035200709938332},
                 {0.98596551184380088, 0.71976089088801487}, {0.98195302226840564, 0.71679011312774987}, -1);
  for (bool swap : {false, true}) {
    std::vector<CurveHit> hits;
    intersect(swap ? above : below, swap ? below : above, hits);
    for (const CurveHit& h : hits) EXPECT_LT((h.p - p).norm(), 1e-9) << "a crossing away from P at " << h.p.transpose();
  }
  expect_valid_mesh({{0, 0}, {1.25, 0}, {1.25, 0.79999999999999982}, {0, 0.79999999999999982}},
                    {Curve::segment(p, {0.98195302226840653, 0.71679011312774987}), below, above});
}

}  // namespace
