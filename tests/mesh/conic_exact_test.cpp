// Exact predicates on conic arcs (mesh/conic_exact.h, §3.1, §3.3.2): comparisons of branch y's
// at an x, and the real roots of the resultant of two conics with the sign of y1 - y2 beside
// each. Oracles: closed forms (square roots of rationals) and the crossings of the two conics
// computed in 40-digit arithmetic (sympy's resultant of the exact rational coefficients and its
// nroots, each root's y checked on both conics), never the double code itself.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "mesh/conic_exact.h"
#include "mesh/curve.h"
#include "mesh/receiver_mesh.h"

using namespace penumbra;

namespace {

// The unit circle x^2 + y^2 - 1 = 0 and the line-free conic y^2 - 2 = 0 (y = +-sqrt 2).
const Conic kCircle{1, 0, 1, 0, 0, -1};

TEST(ConicExact, BranchYAgainstSquareRoots) {
  // The doubles 0.6 and 0.8 are 0.59999999999999997780 and 0.80000000000000004441; the upper
  // branch's y at that x is sqrt(1 - x^2) = 0.80000000000000001665: below the double 0.8 (a
  // point 3e-17 above the arc, which rounding in double cannot tell).
  int s = 2;
  ASSERT_TRUE(exact::compare_branch_y(kCircle, 1, 0.6, 0.8, &s));
  EXPECT_EQ(s, -1);
  ASSERT_TRUE(exact::compare_branch_y(kCircle, -1, 0.6, -0.8, &s));
  EXPECT_EQ(s, 1);
  // At x = 0.5 (exact): y = sqrt(0.75) = 0.86602540378443864676; the doubles either side.
  ASSERT_TRUE(exact::compare_branch_y(kCircle, 1, 0.5, 0.8660254037844386, &s));
  EXPECT_EQ(s, 1);
  ASSERT_TRUE(exact::compare_branch_y(kCircle, 1, 0.5, std::nextafter(0.8660254037844386, 1.0), &s));
  EXPECT_EQ(s, -1);
  // Outside the circle's x-range the branch has no point.
  EXPECT_FALSE(exact::compare_branch_y(kCircle, 1, 1.0000000000000002, 0.0, &s));
  // At its vertical tangent both branches meet: y = 0 exactly.
  ASSERT_TRUE(exact::compare_branch_y(kCircle, 1, 1.0, 0.0, &s));
  EXPECT_EQ(s, 0);
}

TEST(ConicExact, TwoBranchesAtAnX) {
  // Circle of radius sqrt 2 (x^2 + y^2 - 2) against the unit circle at x = 0.5: the upper
  // branches differ by sqrt(1.75) - sqrt(0.75) > 0; the big circle's lower branch lies below
  // the unit circle's upper one, and equal circles compare equal.
  const Conic big{1, 0, 1, 0, 0, -2};
  int s = 2;
  ASSERT_TRUE(exact::compare_branch_y(big, 1, kCircle, 1, 0.5, &s));
  EXPECT_EQ(s, 1);
  ASSERT_TRUE(exact::compare_branch_y(big, -1, kCircle, 1, 0.5, &s));
  EXPECT_EQ(s, -1);
  ASSERT_TRUE(exact::compare_branch_y(kCircle, 1, kCircle, 1, 0.5, &s));
  EXPECT_EQ(s, 0);
  // Scaled coefficients (2x^2 + 2y^2 - 2) give the same branch: sqrt(D) / 2c is scale-free.
  ASSERT_TRUE(exact::compare_branch_y(Conic{2, 0, 2, 0, 0, -2}, 1, kCircle, 1, 0.25, &s));
  EXPECT_EQ(s, 0);
  // A conic linear in y (c = 0): x y - 1 = 0, y = 1 / x; at x = 0.75 4/3 against the circle's
  // sqrt(0.4375) = 0.661.
  ASSERT_TRUE(exact::compare_branch_y(Conic{0, 1, 0, 0, 0, -1}, 1, kCircle, 1, 0.75, &s));
  EXPECT_EQ(s, 1);
}

TEST(ConicExact, ResultantRootsOfTwoCircles) {
  // x^2 + y^2 = 1 and (x - 1)^2 + y^2 = 1 meet at x = 1/2, y = +-sqrt(3)/2: the resultant has
  // one distinct real root (double: both crossings share x), where the upper branches cross.
  const Conic c2{1, 0, 1, -2, 0, 0};
  std::vector<exact::BranchRoot> r;
  ASSERT_TRUE(exact::branch_roots(kCircle, 1, c2, 1, 0.0, 1.0, {}, r));
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].x, 0.5);
  // Left of 1/2 the unit circle is above the shifted one, right of it below.
  EXPECT_EQ(r[0].left, 1);
  EXPECT_EQ(r[0].right, -1);
  // The upper branch of one and the lower of the other never meet: no sign change.
  ASSERT_TRUE(exact::branch_roots(kCircle, 1, c2, -1, 0.0, 1.0, {0.49}, r));
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].left, 1);
  EXPECT_EQ(r[0].right, 1);
  // Proportional conics: the resultant vanishes identically.
  EXPECT_FALSE(exact::branch_roots(kCircle, 1, Conic{3, 0, 3, 0, 0, -3}, 1, -1.0, 1.0, {}, r));
}

// Found by fuzz_mesh (receiver the square [1e-6, 2e-6] x [-2e-6, -1e-6]): a circle (radius
// 2.6e-7) and an ellipse with the same vertical tangents to 6e-13 in x, the ellipse 5 times
// flatter. They cross four times, two crossings near each vertical tangent, 4e-14 apart in x and
// 2.3e-10 in y. The double roots of the resultant there are 3e-14 off and were merged into one,
// whose left witness lay beyond the lower crossing: the lower branches' crossing near the left
// tangent and the upper branches' near the right one were lost, and the ellipse's pieces ran
// across the circle ("edge ends lie in different faces").
const Conic kCircleNearTangent{0.99423537532151951, -0.00033736226781407524, 1, -2.531425010602422e-06,
                               3.8186111883408542e-06, 5.189461366136483e-12};
const Conic kFlatEllipse{0.037386410544244297, 0, 1, -9.5165408658076377e-08, 3.8181818181818182e-06,
                         3.7026879046832388e-12};
// sympy: resultant of the two conics in y, nroots(n=40), y from the first conic checked on the second.
const Vec2 kCrossings[4] = {{1.0141370900804471880e-6, -1.9092027300532328006e-6},
                            {1.0141371301067680441e-6, -1.9089756795062488933e-6},
                            {1.5313174153477774639e-6, -1.9092061386755291959e-6},
                            {1.5313174553740983059e-6, -1.9089790881286255211e-6}};

std::vector<Curve> circle_arcs() {
  return {Curve::arc(kCircleNearTangent, {1.232221799069087e-06, -1.6544368377857456e-06},
                     {1.5313174644201464e-06, -1.9090472898041572e-06}, 1),
          Curve::arc(kCircleNearTangent, {1.5313174644201464e-06, -1.9090472898041572e-06},
                     {1.0141370810343987e-06, -1.909134528377661e-06}, -1),
          Curve::arc(kCircleNearTangent, {1.0141370810343987e-06, -1.909134528377661e-06},
                     {1.0210794344798763e-06, -1.8497883247968527e-06}, 1)};
}
std::vector<Curve> ellipse_arcs() {
  return {Curve::arc(kFlatEllipse, {1.5313181020551127e-06, -1.9090909090909091e-06},
                     {1.5313181020551099e-06, -1.9090909090909091e-06}, -1),
          Curve::arc(kFlatEllipse, {1.5313181020551099e-06, -1.9090909090909091e-06},
                     {1.0141364433994348e-06, -1.9090909090909091e-06}, 1),
          Curve::arc(kFlatEllipse, {1.0141364433994348e-06, -1.9090909090909091e-06},
                     {1.5313181020551127e-06, -1.9090909090909091e-06}, -1)};
}
const std::vector<Vec2> kSquare{{1e-6, -2e-6}, {2e-6, -2e-6}, {2e-6, -1e-6}, {1e-6, -1e-6}};

TEST(ConicExact, FourCrossingsNearSharedVerticalTangents) {
  Box2 box;
  for (const Vec2& p : kSquare) box.extend(p);
  std::vector<Vec2> found;
  for (const Curve& a : circle_arcs())
    for (const Curve& b : ellipse_arcs())
      for (bool swap : {false, true}) {
        std::vector<CurveHit> hits;
        intersect(swap ? b : a, swap ? a : b, CurveFrame::of(box), hits);
        if (!swap)
          for (const CurveHit& h : hits) found.push_back(h.p);
      }
  ASSERT_EQ(found.size(), 4u);
  for (const Vec2& x : kCrossings) {
    double best = 1;
    for (const Vec2& p : found) best = std::min(best, (p - x).norm());
    // A thousandth of the distance between the two crossings at one tangent.
    EXPECT_LT(best, 2e-13) << x.transpose();
  }
}

TEST(ConicExact, EllipseInsideCircleMeshesValid) {
  ReceiverMesh::Options opt;
  opt.validate_each_insert = true;
  ReceiverMesh m(kSquare, opt);
  int surface = 0;
  for (const std::vector<Curve>& arcs : {circle_arcs(), ellipse_arcs()}) {
    ++surface;
    for (const Curve& c : arcs) {
      Generator g;
      g.type = SurfaceType::EEE;
      g.surface = surface;
      ASSERT_NO_THROW(m.insert(c, g, m.last_hint()));
    }
  }
  EXPECT_EQ(m.validate(), "");
}

}  // namespace

namespace {

// Found by fuzz_mesh (receiver the triangle (-1e-4, 3e-4), (0, 3e-4), (-7e-5, 3.9e-4)): an
// ellipse so close to a parabola that b^2 - 4ac = 0.92495^2 - 4 x 0.21389 cancels to 1e-5 of its
// terms. The x-discriminant's roots are its vertical tangent at -7.15e-5 and a far root at
// -1.9e13; its sign at their midpoint, in double, put the arc's branch domain at (-inf, -1.9e13)
// and every crossing of the arc was dropped ("edge ends lie in different faces"). The sign is
// decided exactly now. Oracle: sympy, the resultant's real roots (40 digits) and the points on
// both conics, restricted to the arc and the ellipse's upper branch.
TEST(ConicExact, NearParabolaArcCrossesAnEllipse) {
  const Conic q0{0.27629380782974328, 0, 1, 4.0188190229780843e-05, -0.00063636363636363641, 1.0250576462244229e-07};
  const Conic q5{0.21388507742109328, 0.92495422031815877, 1, 0.00021892509087024633, -0.00068336596651870395,
                 1.5499527655723734e-07};
  const Curve upper = Curve::arc(q0, {-9.9313600643653429e-05, 0.0003181818181818182},
                                 {-4.6140944810892028e-05, 0.0003181818181818182}, 1);
  const Curve arc = Curve::arc(q5, {-8.0894056398756923e-05, 0.00030818926538338904},
                               {-7.1496133622285879e-05, 0.00037474830852453415}, -1);
  // The far midpoint between the two roots of the x-discriminant: the ellipse has points there.
  EXPECT_EQ(exact::sign_discriminant_at(q5, -9.6370944644465e12), 1);
  Box2 box;
  for (const Vec2& p : {Vec2(-1e-4, 3e-4), Vec2(0, 3e-4), Vec2(-7e-5, 3.9e-4)}) box.extend(p);
  for (bool swap : {false, true}) {
    std::vector<CurveHit> hits;
    intersect(swap ? upper : arc, swap ? arc : upper, CurveFrame::of(box), hits);
    ASSERT_EQ(hits.size(), 1u) << "swap " << swap;
    EXPECT_LT((hits[0].p - Vec2(-7.5173108967177505190e-5, 3.3209730284336309514e-4)).norm(), 1e-15);
  }
}

}  // namespace
