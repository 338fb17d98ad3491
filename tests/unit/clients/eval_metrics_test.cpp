// pdr::eval: metrics on hand-computed trajectories, the dataset readers, the command line, and
// one cheap pass of the real pipeline over a shared recording.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "datasets.h"
#include "pdr/eval/cli.h"
#include "pdr/eval/dataset.h"
#include "pdr/eval/evaluation.h"
#include "pdr/eval/metrics.h"

namespace {

using pdr::Vec3;
using pdr::eval::Alignment;
using pdr::eval::Checkpoint;
using pdr::eval::Trajectory;

constexpr double kTolerance = 1e-9;

// A figure that is not its own mirror image, so rotation and mirror fits differ.
Trajectory truth_curve() {
  Trajectory truth;
  for (int i = 0; i <= 40; ++i) {
    const double t_s = 0.25 * i;
    truth.t_s.push_back(t_s);
    truth.p_m.push_back({1.0 + 2.0 * std::sin(0.3 * t_s), 3.0 + 0.5 * t_s * t_s / 10.0 - t_s,
                         0.2 + 0.05 * t_s});
  }
  return truth;
}

// estimate = start + R(-yaw) * M * (truth - truth_start): the fit must recover yaw (and M).
Trajectory transformed_copy(const Trajectory& truth, double yaw_rad, bool mirror, Vec3 start_m) {
  Trajectory estimate = truth;
  const double c = std::cos(-yaw_rad);
  const double s = std::sin(-yaw_rad);
  const Vec3 origin = truth.p_m.front();
  for (Vec3& p : estimate.p_m) {
    const double x = p.x - origin.x;
    const double y = p.y - origin.y;
    const double rx = c * x - s * y;
    const double ry = s * x + c * y;
    p = {start_m.x + rx, start_m.y + (mirror ? -ry : ry), start_m.z + p.z - origin.z};
  }
  return estimate;
}

TEST(EvalInterpolation, InterpolatesLinearlyAndClampsOutsideTheSpan) {
  const Trajectory trajectory{{1.0, 2.0, 2.0, 4.0},
                              {{0, 0, 0}, {2, 4, 6}, {10, 10, 10}, {20, 10, 0}}, {}};
  const Vec3 mid = pdr::eval::position_at(trajectory, 1.25);
  EXPECT_NEAR(mid.x, 0.5, kTolerance);
  EXPECT_NEAR(mid.y, 1.0, kTolerance);
  EXPECT_NEAR(mid.z, 1.5, kTolerance);
  EXPECT_NEAR(pdr::eval::position_at(trajectory, 3.0).x, 15.0, kTolerance)
      << "equal times take the later position as the start of the next span";
  EXPECT_NEAR(pdr::eval::position_at(trajectory, 0.0).x, 0.0, kTolerance);
  EXPECT_NEAR(pdr::eval::position_at(trajectory, 9.0).x, 20.0, kTolerance);
  EXPECT_THROW(pdr::eval::position_at(Trajectory{}, 0.0), std::invalid_argument);
}

TEST(EvalClosedLoop, KnownEndOffsetGivesKnownDistancesAndPercentOfStepPath) {
  // GIVEN a walk from the origin ending at (3, 4, 12) with one step at (6, 8)
  const std::vector<Vec3> positions{{0, 0, 0}, {1, 1, 1}, {3, 4, 12}};
  const std::vector<Vec3> steps{{6, 8, 0}};
  // WHEN scored as a closed loop
  const auto error = pdr::eval::closed_loop_error(positions, steps);
  // THEN the path is 0 -> (6,8) -> (3,4): 10 + 5 m, and the loop error is 5 m / 13 m
  EXPECT_NEAR(error.horizontal_m, 5.0, kTolerance);
  EXPECT_NEAR(error.distance_3d_m, 13.0, kTolerance);
  EXPECT_NEAR(error.path_length_m, 15.0, kTolerance);
  EXPECT_NEAR(error.horizontal_percent, 100.0 / 3.0, kTolerance);
  EXPECT_NEAR(error.distance_3d_percent, 1300.0 / 15.0, kTolerance);
}

TEST(EvalClosedLoop, NoMovementGivesZeroErrorAndUndefinedPercent) {
  const auto error = pdr::eval::closed_loop_error({{1, 2, 3}, {1, 2, 3}}, {});
  EXPECT_EQ(error.horizontal_m, 0.0);
  EXPECT_EQ(error.path_length_m, 0.0);
  EXPECT_TRUE(std::isnan(error.horizontal_percent));
}

TEST(EvalTrajectory, RotatedAndShiftedCopyOfTruthHasZeroErrorAndFitsRotation) {
  const Trajectory truth = truth_curve();
  const double yaw_rad = 0.7;
  const auto error = pdr::eval::trajectory_error(
      transformed_copy(truth, yaw_rad, false, {0, 0, 0}), truth);
  EXPECT_NEAR(error.rmse_3d_m, 0.0, 1e-9);
  EXPECT_NEAR(error.rmse_horizontal_m, 0.0, 1e-9);
  EXPECT_EQ(error.fit.alignment, Alignment::rotation);
  EXPECT_NEAR(error.fit.yaw_rad, yaw_rad, 1e-9);
  EXPECT_EQ(error.samples, truth.p_m.size());
}

TEST(EvalTrajectory, MirroredCopyOfTruthHasZeroErrorAndFitsMirror) {
  const Trajectory truth = truth_curve();
  const auto error = pdr::eval::trajectory_error(
      transformed_copy(truth, -2.0, true, {5, -7, 1}), truth);
  EXPECT_NEAR(error.rmse_3d_m, 0.0, 1e-9) << "yaw " << error.fit.yaw_rad;
  EXPECT_EQ(error.fit.alignment, Alignment::mirror);
}

TEST(EvalTrajectory, SymmetricSidewaysOffsetGivesKnownRmse) {
  // GIVEN truth offsets (1,0), (-1,0) and an estimate d to the side of both, 0.5 m too high:
  // the offsets cancel in the summed cross product, so the best yaw is 0.
  const double d_m = 0.3;
  const Trajectory truth{{0, 1, 2}, {{0, 0, 0}, {1, 0, 0}, {-1, 0, 0}}, {}};
  const Trajectory estimate{{0, 1, 2}, {{0, 0, 0}, {1, d_m, 0.5}, {-1, d_m, 0.5}}, {}};
  const auto error = pdr::eval::trajectory_error(estimate, truth);
  EXPECT_NEAR(error.fit.yaw_rad, 0.0, kTolerance);
  EXPECT_EQ(error.fit.alignment, Alignment::rotation) << "a tie keeps the plain rotation";
  EXPECT_NEAR(error.rmse_horizontal_m, d_m * std::sqrt(2.0 / 3.0), kTolerance);
  EXPECT_NEAR(error.rmse_3d_m, std::sqrt((2 * d_m * d_m + 2 * 0.25) / 3.0), kTolerance);
}

TEST(EvalTrajectory, EstimateIsInterpolatedAtTheTruthTimes) {
  // GIVEN a straight walk sampled at whole seconds and truth at the half seconds between
  Trajectory estimate;
  Trajectory truth;
  for (int i = 0; i <= 10; ++i) {
    estimate.t_s.push_back(i);
    estimate.p_m.push_back({1.0 * i, 0.5 * i, 0});
    truth.t_s.push_back(i + 0.5);
    truth.p_m.push_back({10.0 + 1.0 * (i + 0.5), 20.0 + 0.5 * (i + 0.5), 3});
  }
  const auto error = pdr::eval::trajectory_error(estimate, truth);
  // THEN only the clamped last truth sample (at 10.5 s, estimate stuck at 10 s) differs
  const double last_m = std::hypot(0.5, 0.25);
  EXPECT_NEAR(error.rmse_horizontal_m, std::sqrt(last_m * last_m / 11.0), 1e-9);
}

std::vector<Checkpoint> square_checkpoints() {
  return {{2.0, 0, 0}, {4.0, 4, 0}, {6.0, 4, 3}, {8.0, 0, 3}, {9.0, -1, 1}};
}

// A dense estimate passing through the checkpoints linearly, transformed like transformed_copy.
Trajectory dense_walk_through(const std::vector<Checkpoint>& checkpoints) {
  Trajectory walk;
  walk.t_s.push_back(0.0);
  walk.p_m.push_back({checkpoints.front().x_m, checkpoints.front().y_m, 0});
  for (const Checkpoint& c : checkpoints) {
    walk.t_s.push_back(c.t_s);
    walk.p_m.push_back({c.x_m, c.y_m, 0.1});
  }
  // A 0.3 s grid plus the corners: without the corners, interpolation would cut them.
  std::vector<double> times_s(walk.t_s);
  for (double t_s = 0.0; t_s <= 10.0; t_s += 0.3) times_s.push_back(t_s);
  std::sort(times_s.begin(), times_s.end());
  Trajectory dense;
  for (const double t_s : times_s) {
    dense.t_s.push_back(t_s);
    dense.p_m.push_back(pdr::eval::position_at(walk, t_s));
  }
  return dense;
}

TEST(EvalCheckpoints, MirroredRotatedCopyHasZeroErrorAndFitsMirror) {
  const auto checkpoints = square_checkpoints();
  const Trajectory estimate = transformed_copy(dense_walk_through(checkpoints), 1.1, true,
                                               {3, 3, 0});
  const auto error = pdr::eval::checkpoint_error(estimate, checkpoints);
  EXPECT_EQ(error.fit.alignment, Alignment::mirror);
  EXPECT_NEAR(error.mean_m, 0.0, 1e-9);
  EXPECT_NEAR(error.final_m, 0.0, 1e-9);
  ASSERT_EQ(error.errors_m.size(), checkpoints.size());
}

TEST(EvalCheckpoints, RotatedCopyFitsRotation) {
  const auto checkpoints = square_checkpoints();
  const Trajectory estimate = transformed_copy(dense_walk_through(checkpoints), -0.4, false,
                                               {0, 0, 0});
  const auto error = pdr::eval::checkpoint_error(estimate, checkpoints);
  EXPECT_EQ(error.fit.alignment, Alignment::rotation);
  EXPECT_NEAR(error.fit.yaw_rad, -0.4, 1e-9);
  EXPECT_NEAR(error.max_m, 0.0, 1e-9);
}

TEST(EvalCheckpoints, SidewaysOffsetGivesKnownMeanAndFinalAfterInterpolation) {
  // GIVEN checkpoints at (0,0), (1,0), (-1,0) and an estimate shifted by (5,5) that is d to the
  // side at the later two, sampled 0.5 s either side of each checkpoint time
  const double d_m = 0.4;
  const std::vector<Checkpoint> checkpoints{{1.0, 0, 0}, {3.0, 1, 0}, {5.0, -1, 0}};
  const Vec3 at_checkpoint_m[] = {{5, 5, 0}, {6, 5 + d_m, 0}, {4, 5 + d_m, 0}};
  const Vec3 half_step_m{0.2, -0.1, 0.05};  // the midpoint of p - v and p + v is p
  Trajectory estimate;
  for (std::size_t i = 0; i < checkpoints.size(); ++i) {
    const Vec3& p = at_checkpoint_m[i];
    estimate.t_s.push_back(checkpoints[i].t_s - 0.5);
    estimate.p_m.push_back({p.x - half_step_m.x, p.y - half_step_m.y, p.z - half_step_m.z});
    estimate.t_s.push_back(checkpoints[i].t_s + 0.5);
    estimate.p_m.push_back({p.x + half_step_m.x, p.y + half_step_m.y, p.z + half_step_m.z});
  }
  const auto error = pdr::eval::checkpoint_error(estimate, checkpoints);
  EXPECT_NEAR(error.errors_m[0], 0.0, kTolerance);
  EXPECT_NEAR(error.mean_m, d_m, kTolerance) << "the first checkpoint is left out of the mean";
  EXPECT_NEAR(error.final_m, d_m, kTolerance);
}

TEST(EvalCheckpoints, NeedsTwoCheckpoints) {
  EXPECT_THROW(pdr::eval::checkpoint_error(truth_curve(), {{1.0, 0, 0}}), std::invalid_argument);
}

TEST(EvalDataset, ReadsCheckpointsAndRejectsBadRows) {
  std::istringstream good("t,x,y\r\n1.5,0,0\r\n2.5,-0.25,1e-1\r\n");
  const auto checkpoints = pdr::eval::read_checkpoints_csv(good, "good");
  ASSERT_EQ(checkpoints.size(), 2u);
  EXPECT_DOUBLE_EQ(checkpoints[1].t_s, 2.5);
  EXPECT_DOUBLE_EQ(checkpoints[1].y_m, 0.1);
  std::istringstream short_row("t,x,y\n1,2\n");
  EXPECT_THROW(pdr::eval::read_checkpoints_csv(short_row, "s"), pdr::eval::DatasetError);
  std::istringstream backwards("t,x,y\n2,0,0\n1,0,0\n");
  EXPECT_THROW(pdr::eval::read_checkpoints_csv(backwards, "b"), pdr::eval::DatasetError);
}

TEST(EvalDataset, ReadsManifestEntriesAndKeepsUnknownTruthKinds) {
  std::istringstream in(R"({"recordings": [
    {"name": "a", "file": "a.csv", "rate_hz": 200, "truth": "checkpoints",
     "checkpoints": "a.checkpoints.csv"},
    {"name": "b", "file": "b.csv", "rate_hz": 50, "truth": "steps"}]})");
  const auto recordings = pdr::eval::read_manifest(in, "test");
  ASSERT_EQ(recordings.size(), 2u);
  EXPECT_EQ(recordings[0].truth, pdr::eval::TruthKind::checkpoints);
  EXPECT_EQ(recordings[0].checkpoints_file, "a.checkpoints.csv");
  EXPECT_EQ(recordings[1].truth, pdr::eval::TruthKind::unsupported);
  EXPECT_EQ(recordings[1].truth_name, "steps");
  std::istringstream broken(R"({"recordings": [{"name": "a"}]})");
  EXPECT_THROW(pdr::eval::read_manifest(broken, "broken"), pdr::eval::DatasetError);
}

TEST(EvalCli, ParsesOptionsAndRejectsUnknownOnes) {
  const auto options = pdr::eval::parse_cli(
      {"--manifest", "m.json", "--only", "a", "--only", "b", "--format", "json", "--jobs", "1"});
  EXPECT_EQ(options.manifest_path, "m.json");
  EXPECT_EQ(options.only, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(options.format, pdr::eval::OutputFormat::json);
  EXPECT_EQ(options.jobs, 1u);
  EXPECT_EQ(pdr::eval::resolve_manifest_path(pdr::eval::parse_cli({"--datasets", "d"})),
            "d/manifest.json");
  EXPECT_THROW(pdr::eval::parse_cli({"--frobnicate", "1"}), std::invalid_argument);
  EXPECT_THROW(pdr::eval::parse_cli({"--format", "xml"}), std::invalid_argument);
  EXPECT_THROW(pdr::eval::parse_cli({"--only"}), std::invalid_argument);
  std::ostringstream out, err;
  EXPECT_EQ(pdr::eval::run_cli({"--jobs", "-1"}, out, err), 2) << err.str();
}

TEST(EvalPipeline, ViconRecordingIsScoredInEveryConfigurationAtBothRates) {
  PDR_REQUIRE_DATASETS();
  // GIVEN the shortest recording with a full truth trajectory
  const auto recordings = pdr::eval::read_manifest_file(pdr::test::dataset("manifest.json"));
  const auto vicon = std::find_if(recordings.begin(), recordings.end(), [](const auto& r) {
    return r.name == "vicon-2017-11-22-11-22-03";
  });
  ASSERT_NE(vicon, recordings.end());
  // WHEN every configuration runs at the native rate and at 100 Hz
  pdr::eval::EvaluationOptions options;
  options.datasets_dir = pdr::test::datasets_dir().string();
  const auto result = pdr::eval::evaluate_recording(*vicon, options);
  // THEN there are 2 x 4 finite scores, bounded by the size of the room plus drift, each over
  // every truth sample but the held ones (this file's marker is hidden in mid-stride at 13.3 s)
  ASSERT_EQ(result.runs.size(), 8u);
  EXPECT_GT(result.truth_samples_held, 62u);
  for (const auto& run : result.runs) {
    const auto* error = std::get_if<pdr::eval::TrajectoryError>(&run.metric);
    ASSERT_NE(error, nullptr);
    EXPECT_EQ(error->samples + result.truth_samples_held, result.runs.front().samples);
    EXPECT_TRUE(std::isfinite(error->rmse_3d_m));
    EXPECT_LT(error->rmse_3d_m, 50.0) << pdr::eval::mode_name(run.config.mode) << " "
                                      << run.rate_hz << " Hz";
    EXPECT_GT(run.diagnostics.steps, 0u);
    // The marker's offset is fitted for every run; it can only lower the residual.
    ASSERT_TRUE(error->lever_arm.has_value());
    EXPECT_LE(error->lever_arm->rmse_3d_m, error->rmse_3d_m + 1e-12);
  }
}

TEST(EvalPipeline, JsonOutputOfOneCheckpointRecording) {
  PDR_REQUIRE_DATASETS();
  std::ostringstream out, err;
  const int status = pdr::eval::run_cli({"--manifest", pdr::test::dataset("manifest.json"),
                                         "--only", "walk-31", "--format", "json"},
                                        out, err);
  ASSERT_EQ(status, 0) << err.str();
  EXPECT_NE(out.str().find("\"mean_m\""), std::string::npos) << out.str().substr(0, 500);
  EXPECT_NE(out.str().find("\"alignment\""), std::string::npos);
}

}  // namespace
