// The completeness verifier (`penumbra verify`): does every face's stored backprojection give
// the visible part of the emitter at every point of the face? For K points strictly inside
// every bounded face of every receiver mesh (the face's interior point, then random points of
// its bounding box that point location puts strictly inside the face), the exact explicit
// backprojection (explicit.h, the oracle) is compared with the face's lists evaluated there:
//   (a) combinatorics: the canonical signature of the evaluated instance (holes grouped under
//       their outer loops at that point) equals the explicit instance's signature;
//   (b) irradiance: |E_face - E_explicit| within the tolerance of E_explicit (luminance: the
//       channel mean), or within the rounding double precision leaves in Eq. 1 there
//       (irradiance_error): where the edge terms cancel (a receiver whose plane leaves a sliver
//       of the emitter above its horizon) both evaluations are rounding, and such points are
//       judged on that absolute scale; everywhere else the check is relative.
// A face is complete when every sample agrees in (a); a complete face whose error in (b)
// exceeds the tolerance is listed apart (`inaccurate`: the lists are right, their evaluation
// is not). Where the explicit instance is the same at
// every checked point of an incomplete face, nothing changes inside it, so no event is missing
// there: the face's lists are wrong (kWrongListsLabel). Otherwise the report guesses
// the missing event from the elements the two instances do not share: a crossing of two
// projected scene edges that share no vertex (an E_eEE or EEE event), one that does share a
// vertex with an element on a scene line (a non-emitter EV event), a plane trace (a blocker
// crossing the emitter plane), else an emitter EV event (a meshing or update-rule error).
// With a grid (VerifyOptions::grid = N), every receiver is also sampled at the centres of an
// N x N grid over its outline's box: each centre strictly inside a bounded face is checked the
// same way against that face's lists. K points per face can miss a small wrong part of a large
// face (a light island a missing event should have cut out); a dense grid does not.
#pragma once
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "backprojection/incremental.h"
#include "events/discontinuity_mesh.h"

namespace penumbra {

class RayTracer;

// The likely_missing of an incomplete face whose explicit instance is the same at all its points.
extern const char* const kWrongListsLabel;
// The likely_missing of a complete face whose irradiance error exceeds the tolerance.
extern const char* const kInaccurateLabel;

struct VerifyOptions {
  int points_per_face = 4;
  uint64_t seed = 1;
  int threads = 0;
  double tolerance = 1e-6;  // worst relative irradiance error allowed
  int grid = 0;             // N > 0: also check an N x N grid of points per receiver
  PolygonId polygon = -1;   // >= 0: check only the receivers of this polygon
};

struct IncompleteFace {
  PolygonId polygon = -1;
  EmitterId emitter = -1;
  int face = -1;
  FaceClass cls = FaceClass::Unknown;
  int points = 0, bad_points = 0;
  Vec3 point;                    // the first disagreeing point (inaccurate faces: the worst)
  std::string stored, expected;  // signatures there: the face's lists, the explicit instance
  std::string likely_missing;
  double worst_relative_error = 0;
};

// A face some grid points of which disagree with its lists (VerifyOptions::grid).
struct GridWrongFace {
  PolygonId polygon = -1;
  EmitterId emitter = -1;
  int face = -1;
  int points = 0, wrong_points = 0;  // grid points in the face, and those that disagree
  Vec3 point;                        // the first disagreeing point
  std::string stored, expected;      // signatures there
  double worst_relative_error = 0;
};

struct VerifyReport {
  long faces_checked = 0, faces_complete = 0, points = 0;
  // The grid (VerifyOptions::grid): points located strictly inside a bounded face, those whose
  // explicit instance differs from the face's lists, the faces holding them.
  int grid = 0;
  long grid_points = 0, grid_wrong_points = 0;
  double grid_worst_relative_error = 0;
  std::vector<GridWrongFace> grid_wrong;
  long faces_without_backprojection = 0;
  // Random candidate points where ReceiverMesh::locate and a crossing-number test on the face's
  // boundary polylines disagree (such points are not used; nonzero means a point-location bug).
  long locate_disagreements = 0;
  double worst_relative_error = 0;
  std::vector<IncompleteFace> incomplete;
  // Complete faces (the same backprojection as the explicit instance at every point) whose
  // irradiance error exceeds the tolerance, `point` where it is worst: an error of Eq. 1's
  // evaluation, not of the mesh. pass() fails on them through worst_relative_error.
  std::vector<IncompleteFace> inaccurate;
  double tolerance = 1e-6;
  // Points (face samples and grid points) judged on Eq. 1's rounding floor: there the tolerance
  // times |E| is below kEq1RoundingUnits rounding scales, finer than double Eq. 1 resolves.
  long rounding_floor_points = 0;
  // Face samples whose instance bounds the same region as the face's lists but names some line
  // or vertex otherwise (coincident lines named differently; a name-only difference, which (a)
  // lets pass), and the faces holding them. With explicit lists it measures whether the oracle's
  // names are the same at every point of a face.
  long renamed_points = 0, renamed_faces = 0;
  bool pass() const {
    return faces_complete == faces_checked && worst_relative_error <= tolerance && grid_wrong_points == 0 &&
           grid_worst_relative_error <= tolerance;
  }
  nlohmann::json to_json() const;
};

// Whether two instances at one point bound the same visible region, whatever the names of
// coincident lines (a receiver's own edges on its horizon, collinear edges of different
// objects): zero-length edges and straight vertices dropped, loops split where they touch
// themselves, then every loop of one equal to a loop of the other point by point within eps.
bool same_visible_region(const BackprojectionInstance& a, const BackprojectionInstance& b, double eps);

// How far apart two double evaluations of Eq. 1 at one point may be, in units of its rounding
// scale (geometry/irradiance.h; the larger of the explicit instance's and the lists' instance's
// at P), and still be the same number as far as double can tell: 16 covers both evaluations (the
// explicit instance's and the face lists', whose vertices are computed differently): measured,
// their difference stays below 1 of the scale on every builtin scene up to 2desks-2chairs, the
// peer models and random solids, but for 5.5 at one 2desks-2chairs point (F = 0.07, where the
// check is relative anyway: the explicit instance's vertices, lifted from the exact arrangement,
// are that far off the 50-digit ones; docs/BENCHMARKS.md, "The verifier's floor from Eq. 1's
// rounding").
constexpr double kEq1RoundingUnits = 16;

// The floor of the relative irradiance error at `tolerance`, in units of that rounding scale
// times the radiance: below it, errors are judged on it (absolute). It is kEq1RoundingUnits /
// tolerance, so that at the floor a difference of kEq1RoundingUnits scales passes whatever the
// tolerance: a tolerance finer than what double Eq. 1 resolves at a point (tolerance |E| below
// kEq1RoundingUnits scales) judges that point on the rounding, not on the tolerance, and the
// report counts such points (VerifyReport::rounding_floor_points) instead of failing exact lists.
constexpr double eq1_rounding_floor(double tolerance) { return kEq1RoundingUnits / tolerance; }
// The floor at the default tolerance 1e-6.
constexpr double kEq1RoundingFloor = eq1_rounding_floor(1e-6);

// The irradiance error at one point as the verifier judges it: |got - want| (worst channel)
// relative to max(|want| (channel mean), floor). NaN anywhere gives +inf, so it cannot pass.
double irradiance_error(const RGB& got, const RGB& want, double floor);

VerifyReport verify_backprojections(const DiscontinuityMesh& dm, const MeshBackprojections& bps,
                                    const RayTracer& tracer, const VerifyOptions& options);

}  // namespace penumbra
