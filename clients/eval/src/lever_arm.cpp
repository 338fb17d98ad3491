// fit_lever_arm: the motion-capture marker's offset from the IMU, fitted with the heading.
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <utility>
#include <vector>

#include "offsets.h"
#include "pdr/eval/metrics.h"

namespace pdr::eval {
namespace {

using detail::dot;
using detail::minus;
using detail::plus;
using detail::scaled;

double norm_sq(const Vec3& a) { return dot(a, a); }

// The columns of R_nav_from_body: R l = l.x c0 + l.y c1 + l.z c2.
std::array<Vec3, 3> rotation_columns(const Quat& q) {
  const double w = q.w, x = q.x, y = q.y, z = q.z;
  return {Vec3{1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)},
          Vec3{2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)},
          Vec3{2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)}};
}

// Inverse of apply_fit: undo the yaw, then the mirror (its own inverse).
Vec3 unapply_fit(const HorizontalFit& fit, const Vec3& v) {
  const double c = std::cos(fit.yaw_rad);
  const double s = std::sin(fit.yaw_rad);
  const Vec3 r{c * v.x + s * v.y, -s * v.x + c * v.y, v.z};
  return fit.alignment == Alignment::mirror ? Vec3{r.x, -r.y, r.z} : r;
}

// Everything the fit needs at one truth time, as offsets from the start.
struct Points : detail::StartOffsets {  // estimate_m: e_i, truth_m: g_i
  std::vector<std::array<Vec3, 3>> d;   // columns of R(t_i) - R(t_0)
};

Points points_of(const Trajectory& estimate, const Trajectory& truth) {
  // Each rotation column as a trajectory of its own: position_at interpolates it linearly,
  // the same way as the positions, so R l is interpolated as the marker itself would be.
  std::array<Trajectory, 3> columns;
  for (Trajectory& c : columns) {
    c.t_s = estimate.t_s;
    c.p_m.reserve(estimate.t_s.size());
  }
  for (const Quat& q : estimate.q_nav_from_body) {
    const auto r = rotation_columns(q);
    for (int k = 0; k < 3; ++k) columns[k].p_m.push_back(r[k]);
  }
  std::array<Vec3, 3> r0;
  for (int k = 0; k < 3; ++k) r0[k] = position_at(columns[k], truth.t_s.front());

  Points p;
  static_cast<detail::StartOffsets&>(p) = detail::offsets_from_start(estimate, truth);
  const std::size_t n = truth.p_m.size();
  p.d.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) p.d[i][k] = minus(position_at(columns[k], truth.t_s[i]), r0[k]);
  }
  return p;
}

Vec3 lever_term(const std::array<Vec3, 3>& d, const Vec3& l) {
  return plus(plus(scaled(d[0], l.x), scaled(d[1], l.y)), scaled(d[2], l.z));
}

struct Sums {
  double squared_3d_m2 = 0.0;
  double squared_horizontal_m2 = 0.0;
};

Sums residual(const Points& p, const std::vector<std::size_t>& idx, const HorizontalFit& fit,
              const Vec3& l) {
  Sums s;
  for (const std::size_t i : idx) {
    const Vec3 r = minus(apply_fit(fit, plus(p.estimate_m[i], lever_term(p.d[i], l))), p.truth_m[i]);
    s.squared_horizontal_m2 += r.x * r.x + r.y * r.y;
    s.squared_3d_m2 += norm_sq(r);
  }
  return s;
}

// Solves the n x n system a x = b (n <= 4) by Gaussian elimination with partial pivoting; a and
// b are overwritten. det, if given, gets the determinant of a (the pivots' product, signed).
template <int N>
bool solve_small(double (&a)[N][N], double (&b)[N], double (&x)[N], double* det = nullptr) {
  double product = 1.0;
  for (int col = 0; col < N; ++col) {
    int pivot = col;
    for (int row = col + 1; row < N; ++row)
      if (std::abs(a[row][col]) > std::abs(a[pivot][col])) pivot = row;
    if (!(std::abs(a[pivot][col]) > 0.0)) return false;
    if (pivot != col) product = -product;
    std::swap(a[col], a[pivot]);
    std::swap(b[col], b[pivot]);
    product *= a[col][col];
    for (int row = col + 1; row < N; ++row) {
      const double f = a[row][col] / a[col][col];
      for (int k = col; k < N; ++k) a[row][k] -= f * a[col][k];
      b[row] -= f * b[col];
    }
  }
  for (int row = N - 1; row >= 0; --row) {
    double sum = b[row];
    for (int k = row + 1; k < N; ++k) sum -= a[row][k] * x[k];
    x[row] = sum / a[row][row];
  }
  if (det) *det = product;
  return true;
}

// Least-squares l for a fixed heading: (sum D^T D) l = sum D^T (A^-1 g - e). Returns false when
// the normal matrix is near singular (attitude nearly constant: the offset is not observable).
bool solve_lever(const Points& p, const std::vector<std::size_t>& idx, const HorizontalFit& fit,
                 Vec3& l) {
  double n[3][3] = {};
  double b[3] = {};
  for (const std::size_t i : idx) {
    const Vec3 target = minus(unapply_fit(fit, p.truth_m[i]), p.estimate_m[i]);
    for (int j = 0; j < 3; ++j) {
      b[j] += dot(p.d[i][j], target);
      for (int k = 0; k < 3; ++k) n[j][k] += dot(p.d[i][j], p.d[i][k]);
    }
  }
  const double trace = n[0][0] + n[1][1] + n[2][2];
  double x[3] = {};
  double det = 0.0;
  if (!solve_small(n, b, x, &det)) return false;
  // Every direction of l must move the marker: the smallest eigenvalue bounds det from above
  // by lambda_min * trace^2, so this refuses a rank-deficient system relative to its own scale.
  if (!(trace > 0.0) || !(det > 1e-6 * trace * trace * trace)) return false;
  l = {x[0], x[1], x[2]};
  return true;
}

HorizontalFit heading_for(const Points& p, const std::vector<std::size_t>& idx, const Vec3& l,
                          Alignment alignment) {
  std::vector<Vec3> e;
  std::vector<Vec3> g;
  e.reserve(idx.size());
  g.reserve(idx.size());
  for (const std::size_t i : idx) {
    e.push_back(plus(p.estimate_m[i], lever_term(p.d[i], l)));
    g.push_back(p.truth_m[i]);
  }
  return fit_yaw(e, g, alignment);
}

struct Solution {
  bool observable = false;
  Vec3 l;
  HorizontalFit fit;
  Sums sums;
};

// One Gauss-Newton step on (l, yaw) jointly. Alternating the two closed forms alone crawls
// when they are coupled (each undoes part of the other); the joint step does not.
bool gauss_newton_step(const Points& p, const std::vector<std::size_t>& idx, Solution& s) {
  double jtj[4][4] = {};
  double jtr[4] = {};
  for (const std::size_t i : idx) {
    const Vec3 a_e = apply_fit(s.fit, plus(p.estimate_m[i], lever_term(p.d[i], s.l)));
    const Vec3 r = minus(a_e, p.truth_m[i]);
    const Vec3 j[4] = {apply_fit(s.fit, p.d[i][0]), apply_fit(s.fit, p.d[i][1]),
                       apply_fit(s.fit, p.d[i][2]), Vec3{-a_e.y, a_e.x, 0.0}};  // d/d(yaw)
    for (int m = 0; m < 4; ++m) {
      jtr[m] += dot(j[m], r);
      for (int k = 0; k < 4; ++k) jtj[m][k] += dot(j[m], j[k]);
    }
  }
  double rhs[4] = {-jtr[0], -jtr[1], -jtr[2], -jtr[3]};
  double step[4] = {};
  if (!solve_small(jtj, rhs, step)) return false;
  Solution next = s;
  next.l = plus(s.l, Vec3{step[0], step[1], step[2]});
  next.fit.yaw_rad += step[3];
  next.sums = residual(p, idx, next.fit, next.l);
  if (!(next.sums.squared_3d_m2 <= s.sums.squared_3d_m2)) return false;
  s = next;
  return std::abs(step[0]) + std::abs(step[1]) + std::abs(step[2]) > 1e-12 ||
         std::abs(step[3]) > 1e-12;
}

// fixed_l: only the heading is fitted (the held-out scoring). Both alignments are tried.
Solution solve(const Points& p, const std::vector<std::size_t>& idx, const Vec3* fixed_l) {
  Solution best;
  bool have_best = false;
  for (const Alignment alignment : {Alignment::rotation, Alignment::mirror}) {
    Solution s;
    s.observable = fixed_l != nullptr;
    s.l = fixed_l ? *fixed_l : Vec3{};
    s.fit = heading_for(p, idx, s.l, alignment);
    s.sums = residual(p, idx, s.fit, s.l);
    Vec3 l;
    if (!fixed_l && solve_lever(p, idx, s.fit, l)) {
      // Start from the offset for the plain heading, then refine both together (the problem is
      // nearly linear: a handful of steps).
      s.observable = true;
      s.l = l;
      s.fit = heading_for(p, idx, l, alignment);
      s.sums = residual(p, idx, s.fit, s.l);
      for (int round = 0; round < 20 && gauss_newton_step(p, idx, s); ++round) {
      }
      s.fit.yaw_rad = std::remainder(s.fit.yaw_rad, 2.0 * std::numbers::pi);
    }
    if (!have_best || s.sums.squared_3d_m2 < best.sums.squared_3d_m2) best = s;
    have_best = true;
  }
  return best;
}

}  // namespace

LeverArmFit fit_lever_arm(const Trajectory& estimate, const Trajectory& truth) {
  if (estimate.p_m.empty() || estimate.t_s.size() != estimate.p_m.size() || truth.p_m.empty() ||
      truth.t_s.size() != truth.p_m.size())
    throw std::invalid_argument("fit_lever_arm: empty trajectory or times and positions differ");
  if (estimate.q_nav_from_body.size() != estimate.p_m.size())
    throw std::invalid_argument("fit_lever_arm: the estimate needs an attitude per position");
  const Points p = points_of(estimate, truth);
  const std::size_t n = truth.p_m.size();
  std::vector<std::size_t> all(n);
  std::vector<std::size_t> first;
  std::vector<std::size_t> second;
  const double mid_s = 0.5 * (truth.t_s.front() + truth.t_s.back());
  for (std::size_t i = 0; i < n; ++i) {
    all[i] = i;
    (truth.t_s[i] < mid_s ? first : second).push_back(i);
  }

  LeverArmFit out;
  const Solution whole = solve(p, all, nullptr);
  out.observable = whole.observable;
  out.lever_body_m = whole.l;
  out.fit = whole.fit;
  const auto count = static_cast<double>(n);
  out.rmse_3d_m = std::sqrt(whole.sums.squared_3d_m2 / count);
  out.rmse_horizontal_m = std::sqrt(whole.sums.squared_horizontal_m2 / count);

  const Solution a = solve(p, first, nullptr);
  const Solution b = solve(p, second, nullptr);
  out.lever_first_half_body_m = a.l;
  out.lever_second_half_body_m = b.l;
  const Vec3 none{};
  const double held_out = solve(p, second, &a.l).sums.squared_3d_m2 +
                          solve(p, first, &b.l).sums.squared_3d_m2;
  const double plain = solve(p, second, &none).sums.squared_3d_m2 +
                       solve(p, first, &none).sums.squared_3d_m2;
  out.held_out_rmse_3d_m = std::sqrt(held_out / count);
  out.held_out_plain_rmse_3d_m = std::sqrt(plain / count);
  return out;
}

}  // namespace pdr::eval
