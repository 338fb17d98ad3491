// Shape-keeping downsampling: corners survive, endpoints are kept, order and counts hold.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "pdr/storage/downsample.h"

namespace pdr::storage {
namespace {

Pose pose_at(std::int64_t t_us, double x_m, double y_m) {
  Pose p;
  p.t_us = t_us;
  p.p_nav_m = {x_m, y_m, 0.0};
  return p;
}

/// An L: 500 poses east along x, then 500 north along y. The corner is at index 499.
std::vector<Pose> l_shape() {
  std::vector<Pose> poses;
  for (int i = 0; i < 500; ++i) poses.push_back(pose_at(i, 0.01 * i, 0.0));
  for (int i = 0; i < 500; ++i) poses.push_back(pose_at(500 + i, 4.99, 0.01 * (i + 1)));
  return poses;
}

TEST(StorageDownsample, ShortInputIsReturnedWhole) {
  const std::vector<Pose> poses = {pose_at(0, 0, 0), pose_at(1, 1, 0), pose_at(2, 2, 0)};
  EXPECT_EQ(downsample_keep_shape(poses, 10).size(), 3u);
  EXPECT_TRUE(downsample_keep_shape({}, 10).empty());
}

TEST(StorageDownsample, KeepsEndpointsOrderAndBudget) {
  const std::vector<Pose> poses = l_shape();
  const std::vector<Pose> kept = downsample_keep_shape(poses, 50);
  ASSERT_EQ(kept.size(), 50u);
  EXPECT_EQ(kept.front().t_us, poses.front().t_us);
  EXPECT_EQ(kept.back().t_us, poses.back().t_us);
  for (std::size_t i = 1; i < kept.size(); ++i) EXPECT_LT(kept[i - 1].t_us, kept[i].t_us);
}

TEST(StorageDownsample, KeepsTheCorner) {
  // GIVEN an L-shaped walk WHEN reduced to 10 points THEN the corner pose is among them
  // (every-k-th-point would keep index 444 or 555 and cut the corner).
  const std::vector<Pose> kept = downsample_keep_shape(l_shape(), 10);
  bool corner = false;
  for (const Pose& p : kept) corner = corner || p.t_us == 499;
  EXPECT_TRUE(corner) << "kept " << kept.size() << " poses without t=499";
}

TEST(StorageDownsample, TinyBudgetKeepsEndpoints) {
  const std::vector<Pose> kept = downsample_keep_shape(l_shape(), 2);
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_EQ(kept[0].t_us, 0);
  EXPECT_EQ(kept[1].t_us, 999);
}

}  // namespace
}  // namespace pdr::storage
