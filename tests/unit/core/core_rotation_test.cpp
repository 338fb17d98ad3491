// Rotation helpers of the seed pipeline: the series form of the exponential map against the
// closed form, and the one-sqrt matrix-to-quaternion conversion against Eigen's.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "rotation.h"

namespace pdr::detail {
namespace {

// Rodrigues with the library's sin and cos, the form the series replaces.
Eigen::Matrix3d rotation_exp_closed_form(const Eigen::Vector3d& rotation_rad) {
  const double angle = rotation_rad.norm();
  const Eigen::Matrix3d k = skew(rotation_rad);
  return Eigen::Matrix3d::Identity() + std::sin(angle) / angle * k +
         (1.0 - std::cos(angle)) / (angle * angle) * (k * k);
}

Eigen::Vector3d random_direction(std::mt19937& rng) {
  std::normal_distribution<double> normal;
  return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
}

TEST(RotationExp, SeriesMatchesTheClosedFormToDoubleRounding) {
  // GIVEN angles from 1e-3 rad (a still foot's step) to 1 rad, on both sides of the switch to
  // sin/cos at 0.25 rad
  std::mt19937 rng(7);
  double worst = 0.0;
  for (double angle_rad = 1e-3; angle_rad < 1.0; angle_rad *= 1.07) {
    const Eigen::Vector3d v = angle_rad * random_direction(rng);
    // WHEN both are evaluated THEN they agree entry by entry to a few ulps
    worst = std::max(worst, (rotation_exp(v) - rotation_exp_closed_form(v)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-15);
}

TEST(RotationExp, IsARotationAndTinyAnglesNeedNoSpecialCase) {
  std::mt19937 rng(11);
  for (const double angle_rad : {0.0, 1e-12, 1e-6, 0.01, 0.2499, 0.2501, 3.0}) {
    const Eigen::Matrix3d r = rotation_exp(angle_rad * random_direction(rng));
    EXPECT_LT((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-15)
        << "angle " << angle_rad;
    EXPECT_NEAR(r.determinant(), 1.0, 1e-15) << "angle " << angle_rad;
  }
  EXPECT_EQ(rotation_exp(Eigen::Vector3d::Zero()), Eigen::Matrix3d::Identity());
}

TEST(QuatFromRotation, MatchesEigenOnEveryBranch) {
  // GIVEN rotations of every size about random axes: positive trace, and each of the three
  // diagonal entries largest (angles near pi about x, y and z)
  std::mt19937 rng(3);
  std::vector<Eigen::Vector3d> rotations;
  for (int i = 0; i < 2000; ++i) {
    rotations.push_back(std::uniform_real_distribution<double>(0.0, 3.14)(rng) *
                        random_direction(rng));
  }
  for (int axis = 0; axis < 3; ++axis) {
    rotations.push_back(3.1 * Eigen::Vector3d::Unit(axis));
    rotations.push_back(std::numbers::pi * Eigen::Vector3d::Unit(axis));
  }
  for (const Eigen::Vector3d& v : rotations) {
    const Eigen::Matrix3d m = rotation_exp(v);
    // WHEN converted THEN the same quaternion (same sign, not just the same rotation) as
    // Eigen's conversion, normalised
    const Eigen::Quaterniond expected = Eigen::Quaterniond(m).normalized();
    const Eigen::Quaterniond q = quat_from_rotation(m);
    EXPECT_LT((q.coeffs() - expected.coeffs()).cwiseAbs().maxCoeff(), 1e-15)
        << "rotation " << v.transpose() << ": " << q.coeffs().transpose() << " vs "
        << expected.coeffs().transpose();
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
  }
}

}  // namespace
}  // namespace pdr::detail
