// A boundary step between two parallel scene edges (paper §4.1, Fig. 9(a)): a non-emitter EV
// event at an end vertex v of a scene edge e parallel to the scene line L it crosses, where e'
// covers one end of a boundary piece of L' up to v'. Each crossing checked against the explicit
// backprojection (the oracle) on both sides.
#include <gtest/gtest.h>

#include "face_bp_support.h"

namespace penumbra {
namespace {

// builtin:2desks and builtin:2desks-2chairs, the receiver under a drawer front (receivers 202 and
// 341): the desk top's edge e along y over the drawer's parallel edge L. From one side of their
// plane e' covers L' from the top's corner v on, and the boundary steps from L' onto e' at v'
// ("Sl+"); crossing the plane the other way, e' passes into L's hidden side and the step withdraws
// ("Sl-": the corner at v' and the piece of v's other edge down to L' go, the piece of L' runs
// on from the line that met e'). Before, the one flip at the corner named e' x L', which has no
// position (the lines are parallel): the crossing failed its check and the face fell back to
// the explicit lists.
TEST(IncrementalRules, StepBetweenParallelEdgesWithdrawing) {
  for (auto [name, receiver] : {std::pair{"2desks", 202}, std::pair{"2desks-2chairs", 341}}) {
    MeshingOptions o;
    o.threads = 1;
    const auto m = testing::mesh_it(make_builtin_scene(name), o);
    const testing::CrossingTally t = testing::cross_every_edge(*m, receiver);
    t.print(std::string(name) + " receiver " + std::to_string(receiver));
    EXPECT_GT(t.ok_using("Sl- "), 0) << name;
    EXPECT_GT(t.ok_using("Sl+ "), 0) << name;
    EXPECT_EQ(t.wrong, 0) << name;
  }
}

}  // namespace
}  // namespace penumbra
