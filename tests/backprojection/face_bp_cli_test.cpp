// `penumbra verify` and `penumbra mesh --backprojection` end to end: exit codes (0 complete, 1
// incomplete, 0 with --report-only, 2 bad input), the stats keys and the JSON report.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../cli/test_support.h"

namespace penumbra::testing {
namespace {

TEST(VerifyCli, ExitCodesAndReport) {
  const std::string d = temp_dir("verify");
  RunResult r = run_penumbra("verify builtin:simple --points-per-face 2 --threads 1 --json " + d + "/v.json", d);
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("PASS"), std::string::npos);
  const auto j = nlohmann::json::parse(slurp(d + "/v.json"));
  EXPECT_EQ(j["faces_checked"], j["faces_complete"]);
  EXPECT_TRUE(j["pass"].get<bool>());
  // builtin:table is complete with every event class (the default, all); without the
  // non-emitter EV surfaces it is not.
  r = run_penumbra("verify builtin:table --points-per-face 2 --threads 1", d);
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  r = run_penumbra("verify builtin:table --points-per-face 2 --threads 1 --events d0,emitter-ev", d);
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("incomplete: receiver"), std::string::npos);
  r = run_penumbra("verify builtin:table --points-per-face 2 --threads 1 --events d0,emitter-ev --report-only", d);
  EXPECT_EQ(r.exit_code, 0);
  r = run_penumbra("verify builtin:nosuchscene", d);
  EXPECT_EQ(r.exit_code, 2);
}

// A tolerance below double Eq. 1's rounding: every face complete and the run passes. Where the
// tolerance asks more than double Eq. 1 resolves, points are judged on its rounding floor and
// counted (stdout and "rounding_floor_points" in the JSON), not failed: the floor tied to the
// default tolerance failed exact lists there.
TEST(VerifyCli, ToleranceBelowTheRoundingIsReported) {
  const std::string d = temp_dir("verify-tol");
  const RunResult r = run_penumbra(
      "verify builtin:simple --points-per-face 2 --threads 1 --tolerance 1e-16 --json " + d + "/v.json", d);
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("on Eq. 1's rounding floor"), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(slurp(d + "/v.json"));
  EXPECT_EQ(j["faces_checked"], j["faces_complete"]);
  EXPECT_TRUE(j["incomplete"].empty());
  EXPECT_TRUE(j["inaccurate"].empty());
  EXPECT_GT(j["rounding_floor_points"].get<long>(), 0);
  EXPECT_LE(j["worst_relative_error"].get<double>(), 1e-16);
}

TEST(MeshCli, BackprojectionStatsAndLists) {
  const std::string d = temp_dir("meshbp");
  for (const char* m : {"incremental", "explicit", "none"}) {
    const RunResult r = run_penumbra(std::string("mesh builtin:simple --threads 1 --backprojection ") + m +
                                         " --stats " + d + "/s.json -o " + d + "/m.json",
                                     d);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto s = nlohmann::json::parse(slurp(d + "/s.json"));
    EXPECT_EQ(s["bp_method"], m);
    EXPECT_TRUE(s.contains("bp_time_s"));
    EXPECT_EQ(s["bp_fallbacks"], 0);
    const auto j = nlohmann::json::parse(slurp(d + "/m.json"));
    if (std::string(m) == "none") {
      EXPECT_FALSE(j.contains("backprojections"));
    } else {
      ASSERT_TRUE(j.contains("backprojections"));
      const auto& face = j["receivers"][0]["faces"][0];
      ASSERT_TRUE(face.contains("backprojection"));
      EXPECT_LT(face["backprojection"].get<int>(), int(j["backprojections"].size()));
    }
  }
}

}  // namespace
}  // namespace penumbra::testing
