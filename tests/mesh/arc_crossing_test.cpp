// Arc-arc crossings of the receiver mesh (§3.1, §3.3): the E_eEE and EEE conic arcs of the desk
// scenes, extracted from the insertion sequences on which meshing failed (each sequence shrunk to
// the fewest curves that still failed). The oracle is the crossing of the two conics computed in
// 60-digit arithmetic (mpmath's findroot on the two implicit equations, from the coefficients
// below), and, for the mesh sequences, the mesh's own invariants (validate() after every insertion,
// face areas tiling the receiver, interior points locating back).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "geometry/predicates.h"
#include "mesh/conic_exact.h"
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

// builtin:office-3 (a 0.7 x 0.35 receiver): an E_eEE arc, steep (x spans 7.7e-5 over a rise of
// 3.2e-2) on a conic whose y^2 coefficient is -9.7e-18, crosses a flat E_eEE arc transversally;
// y1 - y2 is 3e-3 on both sides of the root. The small root's rounding was bounded by the large
// root's over |c| (~1e12 here), so neither side witnessed a sign and the crossing was dropped.
const Conic kOffice3Steep{0.79431743033356472,   -0.010360735866382899, -9.6628302836982999e-18, -1,
                          0.0062082754225951057, 0.31282171993288344};
const Conic kOffice3Flat{-8.3999732934787445e-19, 0.013043571084714479, 1,
                         -0.0018507058875876293,  -0.26580102250118187, 0.017700291379707991};

TEST(ArcCrossing, SteepArcOnAConicWithATinySquareTerm) {
  const Curve steep = Curve::arc(kOffice3Steep, {0.58062268132438677, 0.0961912029727746},
                                 {0.58069977961981922, 0.12776154750546351}, 1);
  const Curve flat = Curve::arc(kOffice3Flat, {0.53021787694645039, 0.12341277155279312},
                                {0.58813164495860659, 0.12228981784044647}, -1);
  const Vec2 exact(0.58068679764949348128, 0.12243071375805150529);
  expect_one_crossing(steep, flat, exact);
}

// The receiver's insertion sequence (258 curves), shrunk to the 8 with which the flat arc, not
// split at the steep one, joined two faces ("edge ends lie in different faces").
TEST(ArcCrossing, Office3InsertionSequence) {
  expect_valid_mesh(
      {{0, 0}, {0.69999999999999996, 0}, {0.69999999999999984, 0.34999999999999998}, {0, 0.34999999999999998}},
      {
          Curve::segment({0.58947368421052604, 0.11368421052631571}, {0.58947368421052637, 0.12208703591540357}),
          Curve::segment({0.48737484678593973, 0.088159501170169977}, {0.58947368421052582, 0.11368421052631615}),
          Curve::arc(kOffice3Steep, {0.58062268132438677, 0.0961912029727746},
                     {0.58069977961981922, 0.12776154750546351}, 1),
          Curve::arc(Conic{6.3064414880271242e-17, -1, 0.013043571084714541, 0.14188644164759734, 0.46216427868001314,
                           -0.067030707558695196},
                     {0.48737484678594239, 0.088159501170170837}, {0.53021787694645439, 0.12341277155279329}, -1),
          Curve::arc(Conic{-0.01304357108471454, -1, -9.3317475193639189e-16, 0.15116509215358503, 0.5992118226600982,
                           -0.085748211220636972},
                     {0.580699779619819, 0.12776154750546351}, {0.58315789473684299, 0.12650252200244111}, 1),
          Curve::arc(Conic{0.01304357108471454, 1, 9.3317475193639189e-16, -0.15116509215358501, -0.59921182266009831,
                           0.085748211220637041},
                     {0.58315789473684321, 0.12650252200244089}, {0.58813164495860726, 0.12228981784044647}, -1),
          Curve::arc(Conic{0, 0, 0, -0.15109984656015876, -1, 0.21115641915086328},
                     {0.5881316449586057, 0.12228981784044649}, {0.58947368421052615, 0.12208703591540357}, 1),
          Curve::arc(kOffice3Flat, {0.53021787694645039, 0.12341277155279312},
                     {0.58813164495860659, 0.12228981784044647}, -1),
      });
}

// fuzz_mesh: two nearly coincident circles (radius 0.46, centres 1e-9 apart) whose arcs end at
// their right vertical tangents, 7.5e-9 apart. The second arc's end is a T-junction on the first,
// which is split there: its piece up to the tangent vertex is 1.1e-16 wide and 8.1e-9 high, and
// the second arc's piece between the same two vertices (its chord) lies on it. The arc's distance
// took only points (x, y(x)) at the three doubles of its x-range, 4e-9 from the chord, so the two
// were not merged and were linked on inconsistent sides ("edge ends lie in different faces").
const Conic kCircleA{0.91666666666666674, 0, 0.91666666666666674, 0.16666666666666669, -1, 0.036346311733249474};
const Conic kCircleB{0.91661243803393799, -2.6478153304547963e-08, 0.91666666446015377, 0.16665682135789053, -1,
                     0.036360296335666779};

TEST(ArcCrossing, DistanceToAnArcAtItsVerticalTangent) {
  const Curve a =
      Curve::arc(kCircleA, {0.42497326203208541, 0.54545455358245154}, {0.42497326203208552, 0.54545454545454541}, 1);
  const Curve chord = Curve::segment(a.source(), a.target());
  for (int i = 1; i < 8; ++i) {
    EXPECT_LT(a.distance(chord.point_at(i / 8.0), nullptr), 1e-12) << i;
    EXPECT_LT(chord.distance(a.point_at(i / 8.0), nullptr), 1e-12) << i;
  }
}

TEST(ArcCrossing, NearlyCoincidentCirclesEndingAtTheirVerticalTangents) {
  expect_valid_mesh(
      {{0, 0}, {1, 0}, {0.29999999999999999, 0.90000000000000002}},
      {
          Curve::arc(kCircleA, {-0.5, 0.85974617782056628}, {0.42497326203208552, 0.54545454545454541}, 1),
          Curve::arc(kCircleB, {-0.5, 0.85973687563939316}, {0.42497326203117602, 0.54545455290524303}, 1),
      });
}

// fuzz_mesh: two nearly coincident ellipses at their left vertical tangents (4e-9 apart in x,
// 1.7e-4 in y). The second ellipse's arcs start at a T-junction on the first's lower arc, 2.9e-13
// left of the second's vertical tangent, and its lower arc touches the first 6.3e-6 below it.
// Insertion took the touching point for that vertex (the first arc's stretch to it lies on the
// second); validate() also checks the second's stretch, whose samples between the two x were all
// at its vertical tangent's y, and found the edges crossing ("edges cross").
TEST(ArcCrossing, TouchingStretchTurningAtAVerticalTangent) {
  const Conic first{1,
                    9.0848086009088925e-05,
                    0.069729797237707822,
                    -0.54547932220527517,
                    -0.038059211607661292,
                    0.011971452591696347};
  const Conic second{1, 0, 0.069729794865042105, -0.54545454545454541, -0.038034433562750242, 0.011964695269505016};
  expect_valid_mesh(
      {{0, 0}, {1, 0}, {1, 1}, {0, 1}},
      {
          Curve::arc(first, {0.012723453836624501, 0.27289664687030046}, {0.11162328882936506, -0.50000000000000011},
                     -1),
          Curve::arc(second, {0.012723457971798531, 0.27272727272727276}, {0.11158818832465012, 1.0454545454545454}, 1),
          Curve::arc(second, {0.012723457971798531, 0.27272727272727276}, {0.11158818832465012, -0.5}, -1),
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

namespace {

// builtin:office-10's floor (10 x 2.8, snap distance 1.04e-8): an E_eEE arc 3.3e-8 long and only
// 1.4e-9 wide in x, its start snapped to a vertex 1.1e-11 off its conic.
const std::vector<Vec2> kOfficeTenFloor{{0, 0},
                                        {0, -1.25},
                                        {0, -2.5},
                                        {0, -3.75},
                                        {0, -5},
                                        {0, -6.25},
                                        {0, -7.5},
                                        {0, -8.75},
                                        {0, -10},
                                        {2.7999999999999998, -10},
                                        {2.7999999999999998, -7.5},
                                        {2.7999999999999998, -5},
                                        {2.7999999999999998, -2.5},
                                        {2.7999999999999998, 0}};
const Conic kOfficeTenArc{0.12884711436838539, 0.10706502449212467, 0, 1, -0.051876767589408818, -0.43948272122226956};
const Curve kTinyArc =
    Curve::arc(kOfficeTenArc, {0.3180261826482047, -6.0819607613459912}, {0.31802618128007909, -6.0819607944061209}, 1);

// From the vertex, the arc runs to the left and down (its end is 3.3e-8 lower and 1.4e-9 to the
// left; the conic's slope there is +24). The chord from the vertex to the arc's point 1e-3 along
// pointed up: seen at the vertex's x the conic is 2.6e-10 above it, more than the arc falls over
// 1e-3 of its length, so the tangent was turned upwards.
TEST(ArcCrossing, TangentAtAnEndOffTheConicFollowsTheArc) {
  const Curve piece = kTinyArc.sub({0.31802618265451688, -6.0819607614579585}, kTinyArc.target());
  const Vec2 t = piece.tangent_out(true);
  EXPECT_LT(t.y(), -0.99);
  EXPECT_LT(t.x(), 0.0);
  const Vec2 back = piece.tangent_out(false);
  EXPECT_GT(back.y(), 0.99);
}

// A vertex 3.7e-9 from the arc's start lies 1.9e-9 beyond its other end in x: snapped to it, the
// sub-arc ran along the conic outside the arc, and the lens it made with the segment had area
// -8e-17. Narrower than the snap distance, the arc is inserted as its chord.
TEST(ArcCrossing, ArcNarrowerThanTheSnapDistance) {
  expect_valid_mesh(kOfficeTenFloor, {Curve::segment({0.31802617932907612, -6.0819607597992178},
                                                     {0.31802618128007853, -6.0819607944061147}),
                                      kTinyArc});
}

// The receiver's insertion sequence, shrunk to the 17 curves with which the same arc, linked in at
// the cluster of vertices around its start, joined two different faces.
TEST(ArcCrossing, OfficeTenInsertionSequence) {
  expect_valid_mesh(
      kOfficeTenFloor,
      {
          Curve::segment({0.39839482004420845, -6.0357335952897202}, {0.39673637023576713, -6.004202312069844}),
          Curve::segment({0.35341756179493378, -6.0807717929892346}, {0.31802618128007976, -6.0819607613919526}),
          Curve::segment({0.35341756179492018, -6.0807717929892355}, {0.35261315981016406, -6.0657752746640892}),
          Curve::segment({0.35261315981020291, -6.0657752746640927}, {0.35068745196106643, -6.0298741784513261}),
          Curve::segment({0.39839482004420235, -6.0357335952897202}, {0.38536962089050442, -6.0298741784513279}),
          Curve::segment({0.35068745196104167, -6.0298741784513252}, {0.36802853642577338, -6.0298741784513252}),
          Curve::segment({0.38536962089050242, -6.0298741784513066}, {0.36802853642577116, -6.0298741784513066}),
          Curve::arc(
              Conic{-0.35208272007715685, -0.015017743396831292, 0, 1, 0.056564015297255271, 0.069429642235374803},
              {0.27506815757686276, -6.0621681639695435}, {0.27319727591851217, -6.0301433271884086}, 1),
          Curve::arc(
              Conic{-0.3520827200771568, -0.015017743396831288, 0, 1, 0.056564015297255257, 0.069429642235374858},
              {0.27319727591850151, -6.0301433271882345}, {0.2681282478568523, -5.9433105629571035}, 1),
          Curve::arc(Conic{0.034144706087908955, 0.05206038631589377, -0.0096154355424326859, 0.24998313090685395,
                           -0.22767193264233052, -1},
                     {0.26812824785696954, -5.9433105629589287}, {0.31120209120042963, -5.9609150055637556}, -1),
          Curve::arc(Conic{-0.013900967707251001, -0.011245741353557156, -0.012678156371016961, -0.10285784325144608,
                           -0.24356188099443607, -1},
                     {0.27506815757688763, -6.0621681639697762}, {0.31802617932907618, -6.0819607597992178}, -1),
          Curve::arc(Conic{-3.8525317321106458e-05, -0.012088810763797529, -0.024423259142238665, -0.075437630494478436,
                           -0.31357850270041632, -1},
                     {0.27853179188960686, -5.943680091758698}, {0.3332457680888492, -5.9509666229704345}, -1),
          Curve::arc(Conic{3.8525317321106513e-05, 0.012088810763797539, 0.024423259142238661, 0.075437630494478491,
                           0.31357850270041632, 1},
                     {0.33324576808884876, -5.9509666229704345}, {0.38172361481822392, -5.9572133082031691}, 1),
          Curve::arc(Conic{0.022444204025268491, 0.12967975730371967, 0.025267416133177595, 1, 0.32904313343105024,
                           0.97337911504739272},
                     {0.38172361481822437, -5.9572133082031753}, {0.39673637023576047, -6.0042023120698449}, 1),
          Curve::arc(Conic{0.28757808097133869, -0.084569797820163758, 0, -1, 0.051256280119623639, 0.4288716956075283},
                     {0.3071154978178563, -5.8884269991596687}, {0.30148416043840065, -5.9599115829924614}, 1),
          Curve::arc(Conic{-0.128847114368386, -0.10706502449212471, 0, -1, 0.051876767589408818, 0.43948272122227017},
                     {0.31802618128007865, -6.0819607944061316}, {0.31337799814499467, -6.1910797476006731}, 1),
          kTinyArc,
      });
}

// fuzz_mesh: an ellipse arc starting on a hyperbola's arc, nearly tangent to it there. The
// touching point was computed on the whole arcs at insertion and again on their pieces by
// validate(): the root search range, the samples halfway to the range's ends and the
// tolerances all followed the arcs' extent, so the pieces "crossed" 4e-7 from the vertex made
// for the whole arcs. Arc-arc hits are now those of the supporting branches over the
// receiver's x-range, restricted to the arcs (curve.h, CurveFrame).
TEST(ArcCrossing, BranchHitsDoNotDependOnTheArcsExtent) {
  expect_valid_mesh(
      {{0, 0}, {1, 0}, {1, 1}, {0, 1}},
      {
          Curve::arc(Conic{0.33180293018468926, 0.95105314977013933, 0.68184547350590663, -0.69780209409379845, -1,
                           0.36678170189011139},
                     {0.39910398094751354, 0.45496445011502373}, {1.5, -0.30167339023562068}, 1),
          Curve::arc(Conic{0.054958613801858222, 0.95066691750450849, -0.054958613801858222, -1, -0.31676137855682301,
                           0.37322083466162648},
                     {0.35572733528496103, -0.49999999999999917}, {0.40089201231101035, 0.58547141737487562}, 1),
      });
}

// fuzz_mesh: two nearly coincident ellipses (coefficients equal to 1e-3) in a heptagon of size
// 1e5 far from the origin, and a segment across both: the same defect as above ("edges cross"
// on the pieces at a point the whole arcs were not split at).
TEST(ArcCrossing, NearlyCoincidentEllipsesAtScale1e4) {
  expect_valid_mesh(
      {{99003.328892062083, 59933.46653975307},
       {72786.778950508437, 94505.760358190324},
       {29411.319693640449, 95564.308874847688},
       {1539.5566400017103, 62312.003466227485},
       {10159.49584933613, 19788.508328436761},
       {48780.14728229936, 14.882621453027323},
       {88319.372692151839, 17881.06981109166}},
      {
          Curve::arc(Conic{1.9884967298722138e-12, 0, 1.3442632349526752e-09, -1.0846345799302984e-07,
                           -7.3323449179236831e-05, 1},
                     {1272.3457971798694, 27272.727272727272}, {53273.108748274681, 27272.727272727272}, -1),
          Curve::arc(Conic{1.9864008892944147e-12, 0, 1.3442653336147876e-09, -1.08349139416059e-07,
                           -7.332356365171569e-05, 1},
                     {1258.612677472724, 27272.727272727276}, {53286.841867981828, 27272.727272727276}, -1),
          Curve::segment({18181.818181818184, -18181.818181818184}, {36363.636363636368, 36363.636363636368}),
      });
}

// fuzz_mesh: a circle touches a hyperbola (curvature radius 2e-10 at its vertex) 7e-13 below
// its vertical tangent, in a 1e-6 receiver; the touching point snaps to the tangent vertex,
// where the circle's tangent is 3e-3 from the hyperbola's vertical one but the circle runs
// below the hyperbola everywhere to the right. Ordered by tangents, the circle's piece was
// linked above it ("CCB is outer but clockwise"); curves leaving a vertex in the same
// x-direction are now ordered by where they run (ReceiverMesh::compare_dirs).
TEST(ArcCrossing, CircleTouchingSharpHyperbolaNearItsVerticalTangent) {
  expect_valid_mesh(
      {{0, 0},
       {9.9999999999999995e-07, 0},
       {9.9999999999999995e-07, 9.9999999999999995e-07},
       {0, 9.9999999999999995e-07}},
      {
          Curve::arc(Conic{0.00038996225844404258, -0.0062477394210495741, 1, 2.6279333491389549e-09,
                           -1.0846613514880412e-06, 2.9438227912178309e-13},
                     {4.3706157130224566e-07, 5.4369599914824609e-07}, {1.5e-06, 5.4197311798495877e-07}, -1),
          Curve::arc(Conic{1, 0, 1, -1.9999999999999999e-06, -1.0909090909090906e-06, 9.8061789299093467e-13},
                     {4.3705882352941173e-07, 5.4545454545454528e-07}, {1.5e-06, 2.8679885120814026e-07}, -1),
      });
}

// The walk to a lonely arc's end leaves an ellipse's right vertical-tangent vertex along a
// segment that enters the ellipse and leaves it across the lower arc: a query direction may
// cross the edges at the vertex, so it is ordered by tangents (a first version of the rule
// above ordered it by where it runs and put the arc inside the ellipse: "hole lies outside its
// outer boundary").
TEST(ArcCrossing, WalkDirectionCrossingAnArcNearItsVerticalTangent) {
  expect_valid_mesh(
      {{-10, 30}, {0, 30}, {0, 40}, {-10, 40}},
      {
          Curve::arc(Conic{2.5266047347948834e-06, -7.7573875444197452e-05, 0.00066357961903579362,
                           0.0030170375293557912, -0.05151961318576094, 1},
                     {-15, 38.055730216413018}, {-3.8799165561803814, 38.592680932938045}, 1),
          Curve::arc(Conic{2.5266047347948834e-06, -7.7573875444197452e-05, 0.00066357961903579362,
                           0.0030170375293557912, -0.05151961318576094, 1},
                     {-15, 37.829670132782702}, {-3.8799165561803814, 38.592680932938045}, -1),
          Curve::arc(Conic{0.00099695940243011458, -6.0669195378609382e-09, 0.0010006137701381013, 0.019939370056188427,
                           -0.06003688687748146, 1},
                     {-9.4992252267560655, 30.011854383258349}, {-9.4990844593163963, 30.000001518575086}, 1),
      });
}

// builtin:2desks rotated 0.37 rad about the vertical: E_eEE traces of edges that were parallel
// before the rotation, conics nearly linear in y (a, c ~ 1e-16: rounding of the rotation). The
// new arc's conic has two vertical tangents 5e-10 apart near x = 0.8126, where y runs off to
// -1e12 and back from +1e12; in double the discriminant of its discriminant cancelled and the
// branch had no vertical tangent, so it "ran on" across the gap and the sign of y1 - y2 changed
// there — taken for a crossing with the other arc, at a point on neither ("edge ends lie in
// different faces"). The insertion sequence is the meshing's, shrunk to the curves that failed.
const Conic kRot037New{0x1.cdae365e14532p-52, 0x1p+0, -0x1.71582b7e76a8ep-55, -0x1.f4ae9e7355b19p-2,
                       -0x1.a0113f0e8d349p-1, 0x1.96833f29daefdp-2};
const Conic kRot037Old{-0x1.ccec23c846bc6p-54, -0x1p+0, 0x1.ccec23c846bc6p-54, 0x1.e90c5bce90c5fp-2,
                       0x1.9a00e871658b1p-1, -0x1.86b113d04931p-2};

// Oracle: the sign of the discriminant in y, exactly, on both sides of and between the roots.
TEST(ArcCrossing, VerticalTangentsOfAConicNearlyLinearInY) {
  double r[2];
  ASSERT_EQ(exact::vertical_tangents(kRot037New, r), 2);
  EXPECT_LT(r[0], r[1]);
  EXPECT_LT(r[1] - r[0], 1e-9);
  EXPECT_NEAR(r[0], 0.8126315789, 1e-9);
  EXPECT_EQ(exact::sign_discriminant_at(kRot037New, r[0] - 1e-12), 1);
  EXPECT_EQ(exact::sign_discriminant_at(kRot037New, 0.5 * (r[0] + r[1])), -1);
  EXPECT_EQ(exact::sign_discriminant_at(kRot037New, r[1] + 1e-12), 1);
  // The same in double where the roots are well separated (a unit circle's at x = -1, 1).
  ASSERT_EQ(exact::vertical_tangents(Conic{1, 0, 1, 0, 0, -1}, r), 2);
  EXPECT_DOUBLE_EQ(r[0], -1);
  EXPECT_DOUBLE_EQ(r[1], 1);
  EXPECT_EQ(exact::vertical_tangents(Conic{0, 1, 0, 0, 0, -1}, r), 0);  // c = 0: no vertical tangent
}

// Oracle: the exact sign of y1 - y2 (exact::compare_branch_y) at 256 points of the arcs' common
// x-range is one sign, so the arcs do not cross.
TEST(ArcCrossing, NoCrossingAcrossTheGapBetweenTwoCloseVerticalTangents) {
  const Curve a = Curve::arc(kRot037New, {0x1.a533b455c0f2ap-1, 0x1.0c291c91944eep-1},
                             {0x1.a1d0316e6c69ep-1, 0x1.2ebf7187ca92cp-1}, 1);
  const Curve b = Curve::arc(kRot037Old, {0x1.9f2615b0cdcfap-1, 0x1.22e9ffd605697p-1},
                             {0x1.a533b455c0f2p-1, 0x1.09d6a31d9f3c4p-1}, -1);
  const double lo = std::max(a.xmin(), b.xmin()), hi = std::min(a.xmax(), b.xmax());
  ASSERT_LT(lo, hi);
  int first = 0;
  for (int i = 1; i < 256; ++i) {
    int s = 0;
    ASSERT_TRUE(exact::compare_branch_y(kRot037New, 1, kRot037Old, -1, lo + (hi - lo) * i / 256.0, &s));
    if (first == 0) first = s;
    ASSERT_EQ(s, first) << "the arcs cross: this case no longer tests what it should";
  }
  Box2 box;
  box.extend({0, 0});
  box.extend({0x1.6666666666668p+0, 0x1.6666666666666p-1});
  std::vector<CurveHit> hits;
  intersect(a, b, CurveFrame::of(box), hits);
  EXPECT_TRUE(hits.empty()) << "hit at (" << hits[0].p.transpose() << ")";
  hits.clear();
  intersect(b, a, CurveFrame::of(box), hits);
  EXPECT_TRUE(hits.empty());
}

TEST(ArcCrossing, RotatedDesksInsertionSequence) {
  expect_valid_mesh(
      {{0x0p+0, 0x0p+0}, {0x1.6666666666667p+0, 0x0p+0}, {0x1.6666666666668p+0, 0x1.6666666666666p-1},
       {0x1p-52, 0x1.6666666666667p-1}},
      {
          Curve::segment({0x1.9f2615b0cdcfp-1, 0x1.22e9ffd605692p-1}, {0x1.a9b3496bc1cdcp-1, 0x1.2ebf7187ca92ap-1}),
          Curve::segment({0x1.a9b3496bc1ceap-1, 0x1.2ebf7187ca936p-1}, {0x1.17b8c3e549761p+0, 0x1.2ebf7187ca92ep-1}),
          Curve::arc(Conic{-0x1.7d63649080189p-52, -0x1p+0, -0x1.311c507399ad4p-51, 0x1.d577337b2f43bp-2,
                           0x1.db8c3e54975fdp-1, -0x1.bb2357446d75p-2},
                     {0x1.c0d68ed53bf8ep-1, 0x1.2ebf7187ca931p-1}, {0x1.a533b455c0f2p-1, 0x1.0c291c91944e9p-1}, 1),
          Curve::arc(Conic{0x1.0344d420a7c9fp-52, 0x1p+0, -0x1.ccec23c846bc5p-54, -0x1.e2febd299da3p-2,
                           -0x1.9a00e871658b1p-1, 0x1.825559e8e1d03p-2},
                     {0x1.a533b455c0f28p-1, 0x1.f743d5880c24cp-2}, {0x1.9f2615b0cdcfap-1, 0x1.078e53740ad76p-1}, 1),
          Curve::arc(kRot037Old, {0x1.9f2615b0cdcfap-1, 0x1.22e9ffd605697p-1},
                     {0x1.a533b455c0f2p-1, 0x1.09d6a31d9f3c4p-1}, -1),
          Curve::arc(kRot037New, {0x1.a533b455c0f2ap-1, 0x1.0c291c91944eep-1},
                     {0x1.a1d0316e6c69ep-1, 0x1.2ebf7187ca92cp-1}, 1),
      });
}

// builtin:2desks-2chairs moved by 1e4 of its sizes: two segments leave vertex Q 0.02 rad apart
// (an EV trace and an E-V trace of one chair edge), a T-junction 3.3e-10 along the upper one
// lies 7.5e-12 above the lower one, and an arc coming from below both ends at Q, passing within
// the snap distance (1e-10) of the T-junction. Routed through the T-junction, its piece ran from
// below the lower segment to above it uncrossed ("edge ends lie in different faces"). Oracle
// besides the mesh's invariants: the thin wedge between the segments is the triangle of their
// ends (its area in closed form), and the receiver holds three faces: the wedge, the sliver
// between the arc, the lower segment and the outline, and the rest.
TEST(ArcCrossing, ArcNotRoutedThroughAVertexBeyondAnEdge) {
  const std::vector<Vec2> outline{{0x0p+0, 0x0p+0}, {0x1.20e8804484abfp-4, 0x0p+0},
                                  {0x1.20e8804484abfp-4, 0x1.1eb851eb8p-4}, {0x0p+0, 0x1.1eb851eb8p-4}};
  const Vec2 q{0x1.c4bf8a8202be1p-5, 0x1.eb851eb9p-5};
  const std::vector<Curve> curves{
      Curve::segment({0x1.20e88043df4d6p-4, 0x1.4aa6f1f2p-5}, q),
      Curve::segment(q, {0x1.20e8804484abfp-4, 0x1.566516fcp-5}),
      Curve::arc(Conic{0x1.4f01f44efdep-3, -0x1.fa85f6f57c583p-1, -0x1p+0, 0x1.b34704c2f06bap-3, 0x1.4a62706bf832p-2,
                       -0x1.9513923fa4a1ep-6},
                 {0x1.c4bf8a9fbc11bp-5, 0x1.eb851e97p-5}, {0x1.20e87ff65523ap-4, 0x1.5b1d15cfp-5}, 1),
      Curve::arc(Conic{-0x1.78e5e106fb6bdp-4, 0x1.e0fe57b779ceep-1, 0x1.8da87da82b087p-2, -0x1p+0,
                       -0x1.97418b8d718c4p-1, 0x1.9485a477baf82p-4},
                 {0x1.20e88047ad675p-4, 0x1.3e91fa03p-5}, {0x1.c4bf8a86adb9bp-5, 0x1.eb851eb3p-5}, -1),
  };
  expect_valid_mesh(outline, curves);
  ReceiverMesh m(outline);
  for (size_t i = 0; i < curves.size(); ++i) {
    Generator g;
    g.surface = int(i);
    m.insert(curves[i], g, m.last_hint());
  }
  ASSERT_EQ(m.bounded_faces().size(), 3u);
  // The wedge: Q and the two segments' ends on the outline (the lower one starts 1e-10 inside
  // it and is moved onto it, a T-junction).
  const double xo = 0x1.20e8804484abfp-4;
  const Vec2 lo_end{xo, 0x1.4aa6f1f2p-5}, hi_end{xo, 0x1.566516fcp-5};
  const double wedge = 0.5 * std::abs(cross2(lo_end - q, hi_end - q));
  const LocateResult in_wedge = m.locate(q + 0.5 * ((lo_end - q) + (hi_end - q)) * 0.999);
  ASSERT_EQ(in_wedge.kind, LocateResult::Kind::Face);
  EXPECT_NEAR(m.area(in_wedge.face), wedge, 1e-9 * wedge);
  // Just below the lower segment near the outline (above the arc) and well below the arc.
  const LocateResult sliver = m.locate({xo - 1e-4, 0x1.4aa6f1f2p-5 - 1e-5}), rest = m.locate({0.01, 0.01});
  ASSERT_EQ(sliver.kind, LocateResult::Kind::Face);
  ASSERT_EQ(rest.kind, LocateResult::Kind::Face);
  EXPECT_NE(sliver.face, rest.face);
  EXPECT_NE(sliver.face, in_wedge.face);
}

// Whether an arc passes above a point is exact when the point lies within the y rounding of the
// arc (ray shooting, winding numbers, angular order of arcs). Oracle: the unit circle's upper
// branch at x = 0.5 is sqrt(0.75), irrational; the correctly rounded sqrt and the sign of
// fma(r, r, -0.75) tell on which side of it r and its neighbouring doubles lie.
TEST(ArcCrossing, ArcAbovePointDecidedExactlyWithinRounding) {
  const Conic circle{1, 0, 1, 0, 0, -1};
  const Curve upper = Curve::arc(circle, {-0.8, 0.6}, {0.8, 0.6}, 1);
  const double r = std::sqrt(0.75), err = std::fma(r, r, -0.75);
  ASSERT_NE(err, 0.0);
  const double below = err > 0 ? std::nextafter(r, 0.0) : r, above = err > 0 ? r : std::nextafter(r, 1.0);
  EXPECT_EQ(upper.compare_y_at_x(0.5, below), 1);
  EXPECT_EQ(upper.compare_y_at_x(0.5, above), -1);
  EXPECT_EQ(upper.compare_y_at_x(0.5, 0.5), 1);
  EXPECT_EQ(upper.compare_y_at_x(0.5, 0.9), -1);
  // Two arcs at one x: the circle against the concentric one x^2 + y^2 = 1 + 2^-51 (f rounded
  // from -(1 + 2^-52)^2), 5e-16 above it at x = 0.5: within the two y's rounding bound.
  const double k = 1 + 0x1p-52;
  const Curve outer = Curve::arc(Conic{1, 0, 1, 0, 0, -k * k}, {-0.8, 0.6}, {0.8, 0.6}, 1);
  EXPECT_EQ(Curve::compare_y_at_x(upper, outer, 0.5), -1);
  EXPECT_EQ(Curve::compare_y_at_x(outer, upper, 0.5), 1);
  EXPECT_EQ(Curve::compare_y_at_x(upper, upper, 0.5), 0);
}

}  // namespace
