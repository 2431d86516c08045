// The explicit backprojection's labels and the verifier's rounding floor (paper §2, §4): per-face
// explicit lists are complete wherever the mesh holds every event — the explicit method names a
// boundary line the same way at every point of a face, even when several scene edges project onto
// it — and the verifier's floor of Eq. 1's rounding does not depend on the tolerance asked.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "backprojection/verifier.h"
#include "face_bp_support.h"
#include "robustness/robustness_support.h"

namespace penumbra {
namespace {

using testing::mesh_it;

// The floor is kEq1RoundingUnits rounding scales whatever the tolerance: where E is below the
// floor a difference of 15 scales passes and one of 17 fails at every tolerance, and above it the
// error stays relative to E (a 1e-10 error of E = 1 fails at 1e-11, passes at 1e-6).
TEST(VerifierFloor, RoundingAllowanceIndependentOfTheTolerance) {
  const double scale = 1e-16;  // Eq. 1's rounding scale at a point, radiance 1
  const RGB zero = RGB::Zero(), one = RGB::Constant(1.0);
  for (const double tol : {1e-3, 1e-6, 1e-11, 1e-15}) {
    const double floor = eq1_rounding_floor(tol) * scale;
    EXPECT_LE(irradiance_error(RGB::Constant(15 * scale), zero, floor), tol) << tol;
    EXPECT_GT(irradiance_error(RGB::Constant(17 * scale), zero, floor), tol) << tol;
  }
  EXPECT_GT(irradiance_error(RGB::Constant(1 + 1e-10), one, eq1_rounding_floor(1e-11) * scale), 1e-11);
  EXPECT_LE(irradiance_error(RGB::Constant(1 + 1e-10), one, eq1_rounding_floor(1e-6) * scale), 1e-6);
  EXPECT_EQ(kEq1RoundingFloor, eq1_rounding_floor(1e-6));
}

// Exact lists pass a tolerance far below what double Eq. 1 resolves at the grazing points
// (builtin:desk, whose receivers' planes cut the light: 1e-11 failed them on the floor tied to
// 1e-6); those points are counted as judged on the floor, more of them than at 1e-6, and a
// planted error still fails.
TEST(VerifierFloor, ExactListsPassAToleranceBelowTheRounding) {
  MeshingOptions o;
  o.threads = 1;
  o.nonemitter_ev = o.eeee = o.eee = true;
  const auto m = mesh_it(make_builtin_scene("desk"), o);
  MeshBackprojections bps = compute_backprojections(m->dm, *m->tracer, BpMethod::Explicit, 1, nullptr);
  VerifyOptions vo;
  vo.points_per_face = 4;
  vo.threads = 1;
  const VerifyReport at6 = verify_backprojections(m->dm, bps, *m->tracer, vo);
  vo.tolerance = 1e-11;
  const VerifyReport at11 = verify_backprojections(m->dm, bps, *m->tracer, vo);
  EXPECT_TRUE(at6.pass()) << at6.worst_relative_error;
  EXPECT_TRUE(at11.pass()) << at11.worst_relative_error << ", " << at11.inaccurate.size() << " inaccurate faces";
  EXPECT_EQ(at11.faces_complete, at11.faces_checked);
  EXPECT_GT(at11.rounding_floor_points, at6.rounding_floor_points);
  EXPECT_EQ(at11.to_json()["rounding_floor_points"], at11.rounding_floor_points);
  std::printf("[ report   ] desk, explicit lists: tolerance 1e-6: worst %.3g, %ld points on the floor; 1e-11: worst "
              "%.3g, %ld points on the floor (of %ld)\n",
              at6.worst_relative_error, at6.rounding_floor_points, at11.worst_relative_error,
              at11.rounding_floor_points, at11.points);

  // A planted error fails at 1e-11 too: one penumbral face given the whole light.
  bool planted = false;
  for (const ReceiverRecord& r : m->dm.receivers())
    for (FaceHandle f : r.mesh->bounded_faces())
      if (!planted && r.mesh->face_class(f) == FaceClass::Penumbra) {
        r.mesh->set_backprojection(f, bps.store.intern(full_lists(r.emitter, m->scene.emitters[r.emitter])));
        planted = true;
      }
  ASSERT_TRUE(planted);
  EXPECT_FALSE(verify_backprojections(m->dm, bps, *m->tracer, vo).pass());
}

// The incomplete faces of a report, one line each (for failure messages).
std::string describe(const VerifyReport& r, size_t limit = 8) {
  std::string s;
  for (size_t i = 0; i < r.incomplete.size() && i < limit; ++i) {
    const IncompleteFace& f = r.incomplete[i];
    s += "\n  receiver " + std::to_string(f.polygon) + " face " + std::to_string(f.face) + " (" +
         std::to_string(f.bad_points) + "/" + std::to_string(f.points) + "): " + f.likely_missing +
         "\n    stored:   " + f.stored + "\n    explicit: " + f.expected;
  }
  return s;
}

MeshingOptions all_events() {
  MeshingOptions o;  // the CLI's --events all
  o.threads = 1;
  o.nonemitter_ev = o.eeee = o.eee = true;
  return o;
}

// builtin:desk rigidly rotated by 0.37 rad about the vertical axis: no edge is axis-aligned any
// more, so parallel and coplanar features hold only to rounding. Every face complete with
// explicit lists.
TEST(ExplicitLabels, RotatedDeskCompleteWithExplicitLists) {
  const Scene desk = make_builtin_scene("desk");
  const Eigen::Affine3d xf(Eigen::AngleAxisd(0.37, Eigen::Vector3d::UnitZ()));
  const auto m = mesh_it(testing::transformed_scene(desk, xf), all_events());
  const VerifyReport r = testing::verify_explicit(*m);
  EXPECT_EQ(r.faces_complete, r.faces_checked) << describe(r);
  EXPECT_TRUE(r.pass()) << r.worst_relative_error;
  std::printf("[ report   ] desk rotated 0.37 rad, explicit lists: %ld / %ld complete, worst %.3g\n", r.faces_complete,
              r.faces_checked, r.worst_relative_error);
}

// The one per-object "closed" property: a closed box faces outward (+1), the same box with every
// polygon's vertex order reversed inward (-1), the floor and the box without its top are open (0).
TEST(ClosedObjects, OrientationOfBoxesAndOpenSurfaces) {
  const Scene box = testing::floating_box_scene();
  auto of = [](const Scene& s, const std::string& name) {
    const std::vector<int> o = closed_object_orientations(s);
    for (size_t k = 0; k < s.objects.size(); ++k)
      if (s.objects[k].name == name) return o[k];
    return 99;
  };
  EXPECT_EQ(of(box, "box"), 1);
  EXPECT_EQ(of(box, "floor"), 0);
  size_t src = 0;
  for (size_t k = 0; k < box.objects.size(); ++k)
    if (box.objects[k].name == "box") src = k;
  // The box rebuilt: reversed (all faces, each loop backwards), or open (no top).
  auto rebuilt = [&](bool reversed, bool open) {
    SceneBuilder b = testing::floor_and_square_light("test:rebuilt-box");
    const ObjectId o = b.add_object("box", RGB::Constant(0.5), false);
    for (PolygonId p : box.objects[src].polygons) {
      const Polygon& poly = box.polygons[p];
      if (open && poly.normal.z() > 0.5) continue;
      std::vector<Vec3> v;
      for (VertexId id : poly.vertices) v.push_back(box.vertices[id]);
      if (reversed) std::reverse(v.begin(), v.end());
      b.add_polygon(o, v, "side");
    }
    return b.build();
  };
  EXPECT_EQ(of(rebuilt(false, false), "box"), 1);
  EXPECT_EQ(of(rebuilt(true, false), "box"), -1);
  EXPECT_EQ(of(rebuilt(false, true), "box"), 0);
}

}  // namespace
}  // namespace penumbra
