// BoxQpSolver<N> (float, primal active set) checked against an independent double-precision
// reference: Bertsekas' projected Newton method, which changes many bounds at once along the
// projection arc instead of walking a working set. Only fixed-size Eigen types are used, since
// EIGEN_NO_MALLOC is defined for everything that links the core.
#include "swarm/firmware/box_qp.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <limits>
#include <random>

namespace swarm::fw {
namespace {

constexpr int kN = kBlocks;  // 20, the size the MPC uses
using Solver = BoxQpSolver<kN>;
template <int n>
using VecF = Eigen::Matrix<Real, n, 1>;
template <int n>
using MatD = Eigen::Matrix<double, n, n>;
template <int n>
using VecD = Eigen::Matrix<double, n, 1>;

// A problem in the solver's float data.
template <int n>
struct FloatQp {
  Eigen::Matrix<Real, n, n> h;
  VecF<n> c, lo, hi;
  double lambda_min = 1;  // lower bound on the smallest eigenvalue of h
};

// The same problem widened exactly to double, and its reference solution.
template <int n>
struct Reference {
  MatD<n> h;
  VecD<n> c, lo, hi;

  explicit Reference(const FloatQp<n>& q)
      : h(q.h.template cast<double>()), c(q.c.template cast<double>()),
        lo(q.lo.template cast<double>()), hi(q.hi.template cast<double>()) {}

  double objective(const VecD<n>& x) const { return 0.5 * x.dot(h * x) + c.dot(x); }
  // Scale of the gradient at x, max_i |c_i| + sum_j |H_ij x_j|: KKT tolerances are relative to it.
  double gradient_scale(const VecD<n>& x) const {
    return (c.cwiseAbs() + h.cwiseAbs() * x.cwiseAbs()).maxCoeff();
  }
  // Largest violation of the KKT sign conditions; a bound counts as active only when hit exactly.
  double kkt_violation(const VecD<n>& x) const {
    const VecD<n> g = h * x + c;
    double v = 0;
    for (int i = 0; i < n; ++i) {
      if (lo[i] == hi[i]) continue;
      v = std::max(v, x[i] == lo[i] ? -g[i] : (x[i] == hi[i] ? g[i] : std::fabs(g[i])));
    }
    return v;
  }

  // Projected Newton (Bertsekas 1982): Newton step on the variables not held by an epsilon-active
  // bound, diagonally scaled gradient on the rest, projection onto the box, Armijo backtracking.
  VecD<n> solve() const {
    VecD<n> x = VecD<n>::Zero().cwiseMax(lo).cwiseMin(hi);
    for (int it = 0; it < 200 && kkt_violation(x) > 1e-13 * gradient_scale(x); ++it) {
      const VecD<n> g = h * x + c;
      const double w = (x - (x - g).cwiseMax(lo).cwiseMin(hi)).cwiseAbs().maxCoeff();
      MatD<n> k = h;  // block-diagonal: H_FF on the free set, diag(H_ii) on the held set
      std::array<bool, n> free{};
      for (int i = 0; i < n; ++i) {
        const double eps = std::min(w, 0.25 * (hi[i] - lo[i]));
        free[i] = lo[i] < hi[i] && !(x[i] <= lo[i] + eps && g[i] > 0) &&
                  !(x[i] >= hi[i] - eps && g[i] < 0);
        if (!free[i]) {
          k.row(i).setZero();
          k.col(i).setZero();
          k(i, i) = h(i, i);
        }
      }
      const VecD<n> d = Eigen::LLT<MatD<n>>(k).solve(g);
      const double f0 = objective(x);
      VecD<n> xa;
      for (double alpha = 1; alpha > 1e-20; alpha *= 0.5) {
        xa = (x - alpha * d).cwiseMax(lo).cwiseMin(hi);
        double decrease = 0;  // Bertsekas' sufficient-decrease term
        for (int i = 0; i < n; ++i) decrease += g[i] * (free[i] ? alpha * d[i] : x[i] - xa[i]);
        if (objective(xa) <= f0 - 1e-4 * decrease) break;
      }
      x = xa;
    }
    return x;
  }
};

// ---- problem generators ----------------------------------------------------------------------

// H = (M'M + eps I) / (lambda_max + eps), M random k x N, k <= N: eigenvalues in [1/cond, 1].
Solver::Mat random_spd(std::mt19937& rng, double cond) {
  std::normal_distribution<double> normal;
  const int k = std::uniform_int_distribution<int>(1, kN)(rng);
  MatD<kN> m = MatD<kN>::Zero();
  for (int r = 0; r < k; ++r)
    for (int j = 0; j < kN; ++j) m(r, j) = normal(rng);
  const MatD<kN> mtm = m.transpose() * m;
  VecD<kN> v = VecD<kN>::Ones();
  for (int it = 0; it < 300; ++it) v = (mtm * v).normalized();  // power iteration
  const double lambda = v.dot(mtm * v);
  const double eps = lambda / std::max(cond - 1, 1e-9);
  return ((mtm + eps * MatD<kN>::Identity()) / (lambda + eps)).cast<Real>();
}

// The MPC Hessian as MpcTables builds it: 200 steps of 11.4 ms, blocks 10x1, 9x10, 1x100, a double
// integrator driven by a first-order lag a[k+1] = 0.98 a[k] + 5e-5 u[k]; unit position weight and
// input weight 1e-6 x block length on the diagonal. Kept at its physical scale (entries ~1e-4).
Solver::Mat mpc_hessian() {
  constexpr int kSteps = 200;
  constexpr double kDt = 0.0114, kInputWeight = 1e-6;
  const std::array<int, kN> len = {1,  1,  1,  1,  1,  1,  1,  1,  1,  1,
                                   10, 10, 10, 10, 10, 10, 10, 10, 10, 100};
  std::array<double, kSteps + 1> s{};  // position k steps after a unit input impulse
  double pos = 0, vel = 0, acc = 0;
  for (int k = 0; k <= kSteps; ++k) {
    s[k] = pos;
    pos += kDt * vel;
    vel += kDt * acc;
    acc = 0.98 * acc + (k == 0 ? 5e-5 : 0.0);
  }
  MatD<kN> h = MatD<kN>::Zero();
  for (int k = 1; k <= kSteps; ++k) {  // row of the predicted position k steps ahead
    VecD<kN> row = VecD<kN>::Zero();
    for (int b = 0, start = 0; b < kN; start += len[b], ++b)
      for (int j = start; j < start + len[b] && j < k; ++j) row[b] += s[k - j];
    h += row * row.transpose();
  }
  for (int b = 0; b < kN; ++b) h(b, b) += kInputWeight * len[b];
  return h.cast<Real>();
}

// Unconstrained optimum x0 (c = -H x0); each box excludes x0_i with probability p_cut, so p_cut = 0
// gives an interior optimum and large p_cut many active bounds. Odd indices use the MPC Hessian.
FloatQp<kN> random_qp(std::mt19937& rng, int index) {
  std::uniform_real_distribution<double> unit(0, 1);
  const std::array<double, 5> p_cuts = {0, 0.1, 0.25, 0.5, 0.8};
  const double p_cut = p_cuts[index % 5];
  const bool mpc = index % 2 == 1;
  const double scale = mpc ? 300 : 1;  // MPC input units, box ~[-300, 300]
  FloatQp<kN> q;
  if (mpc) {
    q.h = mpc_hessian();
    q.lambda_min = 0.99e-6;  // input weight x shortest block (the tracking term is PSD)
  } else {
    const double cond = std::pow(10.0, 4 * unit(rng));
    q.h = random_spd(rng, cond);
    q.lambda_min = 0.99 / cond;
  }
  Solver::Vec x0;
  for (int i = 0; i < kN; ++i) {
    x0[i] = static_cast<Real>(scale * (2 * unit(rng) - 1));
    const double width = scale * (0.2 + 1.3 * unit(rng));
    double lo = x0[i] - width * (0.1 + 0.8 * unit(rng));  // contains x0_i
    if (unit(rng) < p_cut) {                              // excludes x0_i, on either side
      const double gap = scale * (0.05 + 0.5 * unit(rng));
      lo = unit(rng) < 0.5 ? x0[i] + gap : x0[i] - gap - width;
    }
    q.lo[i] = static_cast<Real>(lo);
    q.hi[i] = static_cast<Real>(lo + width);
  }
  q.c = -(q.h * x0);
  return q;
}

// Relative KKT tolerance: above the float rounding of g = Hx + c (N eps |H||x| ~ 2e-6) and the
// solver's own multiplier tolerance (64 eps ~ 8e-6).
constexpr double kKkt = 2e-5;

// Checks a solver result against the reference: feasibility, KKT, objective, distance, stats.
// Returns the relative objective gap; *kkt gets the relative KKT violation.
template <int n>
double expect_optimal(const BoxQpSolver<n>& solver, const FloatQp<n>& q, const VecF<n>& xs,
                      const QpStats& stats, double* kkt = nullptr) {
  const Reference<n> p(q);
  const VecD<n> x = xs.template cast<double>(), ref = p.solve();
  const double gscale = p.gradient_scale(ref);
  EXPECT_LE(p.kkt_violation(ref), 1e-12 * gscale) << "reference did not converge";

  int lower = 0, upper = 0;
  for (int i = 0; i < n; ++i) {
    EXPECT_GE(x[i], p.lo[i]) << "i=" << i;  // exactly inside the box
    EXPECT_LE(x[i], p.hi[i]) << "i=" << i;
    lower += x[i] <= p.lo[i];
    upper += x[i] > p.lo[i] && x[i] >= p.hi[i];
  }
  const double violation = p.kkt_violation(x) / gscale;
  EXPECT_LE(violation, kKkt);
  const VecD<n> a = ref.cwiseAbs();
  const double fscale = 0.5 * a.dot(p.h.cwiseAbs() * a) + p.c.cwiseAbs().dot(a);
  const double gap = (p.objective(x) - p.objective(ref)) / std::max(fscale, 1e-300);
  EXPECT_LE(gap, 1e-6);
  EXPECT_GE(gap, -1e-12) << "reference is not optimal";
  // Strong convexity: KKT violation v (absolute) bounds |x - x*| by about sqrt(n) v / lambda_min.
  const double xtol = std::sqrt(double{n}) * kKkt * gscale / q.lambda_min;
  for (int i = 0; i < n; ++i) EXPECT_NEAR(x[i], ref[i], xtol) << "i=" << i;

  EXPECT_TRUE(stats.converged);
  EXPECT_EQ(stats.residual, solver.kkt_residual(q.c, q.lo, q.hi, xs));
  EXPECT_LE(stats.residual, kKkt * gscale);
  EXPECT_EQ(stats.active_lower, lower);
  EXPECT_EQ(stats.active_upper, upper);
  if (kkt != nullptr) *kkt = violation;
  return gap;
}

bool in_box(const Solver::Vec& x, const Solver::Vec& lo, const Solver::Vec& hi) {
  return ((x.array() >= lo.array()) && (x.array() <= hi.array())).all();
}

// 1. Random problems: unit-scale SPD with condition numbers 1..1e4, and the MPC Hessian.
TEST(BoxQp, RandomProblemsMatchReference) {
  std::mt19937 rng(20240611);
  double max_kkt = 0, max_gap = 0;
  int with_none = 0, with_several = 0, max_iterations = 0;
  for (int k = 0; k < 500; ++k) {
    SCOPED_TRACE(::testing::Message() << "problem " << k << (k % 2 ? " (MPC Hessian)" : ""));
    const FloatQp<kN> q = random_qp(rng, k);
    Solver solver;
    ASSERT_TRUE(solver.init(q.h));
    Solver::Vec x = Solver::Vec::Zero();
    const QpStats stats = solver.solve(q.c, q.lo, q.hi, x, 200);
    double kkt = 0;
    max_gap = std::max(max_gap, expect_optimal(solver, q, x, stats, &kkt));
    max_kkt = std::max(max_kkt, kkt);
    const int active = stats.active_lower + stats.active_upper;
    with_none += active == 0;
    with_several += active >= 3;
    max_iterations = std::max(max_iterations, int{stats.iterations});
    Solver::Vec again = x;  // unchanged problem, warm-started from its solution: one iteration
    EXPECT_EQ(solver.solve(q.c, q.lo, q.hi, again, 200).iterations, 1);
  }
  EXPECT_GE(with_none, 50);
  EXPECT_GE(with_several, 200);
  std::printf("max relative KKT violation %.3g, max relative objective gap %.3g, %d problems "
              "with no active bound, %d with >= 3, max iterations %d\n",
              max_kkt, max_gap, with_none, with_several, max_iterations);
}

// 2-D problem s * (H = [1 .8; .8 1], c = (-1, -1)): unconstrained optimum (5/9, 5/9).
FloatQp<2> two_d(float hi2, float s = 1) {
  FloatQp<2> q;
  q.h << s, 0.8f * s, 0.8f * s, s;
  q.c << -s, -s;
  q.lo << -1, -1;
  q.hi << 0.2f, hi2;
  q.lambda_min = 0.19 * s;
  return q;
}

// 2. Clamping the unconstrained optimum is not optimal for a non-diagonal H.
TEST(BoxQp, TwoDimensionalNotClamping) {
  // x1 = 0.2 on its bound. hi2 = 1: x2 = 1 - 0.8 * 0.2 = 0.84, not the clamped 5/9; g1 = -0.128.
  // hi2 = 0.7: clamping leaves x2 = 5/9 inside the box, yet the optimum has x2 = 0.7 on its bound
  // (g = (-0.24, -0.14)).
  for (const auto& [hi2, x2] : {std::array<float, 2>{1, 0.84f}, std::array<float, 2>{0.7f, 0.7f}}) {
    const FloatQp<2> q = two_d(hi2);
    BoxQpSolver<2> solver;
    ASSERT_TRUE(solver.init(q.h));
    for (const Eigen::Vector2f& start : {Eigen::Vector2f(0, 0), Eigen::Vector2f(5.f / 9, 5.f / 9),
                                         Eigen::Vector2f(-1, -1), Eigen::Vector2f(0.2f, -1)}) {
      Eigen::Vector2f x = start;
      const QpStats stats = solver.solve(q.c, q.lo, q.hi, x, 10);
      EXPECT_EQ(x[0], 0.2f);
      EXPECT_NEAR(x[1], x2, 1e-6);
      expect_optimal(solver, q, x, stats);
    }
  }
}

// 3. Receding horizon: c drifts a little each step. Warm starts need fewer iterations than cold
// ones, and re-solving an unchanged problem from its own solution takes exactly one iteration.
TEST(BoxQp, WarmStartReducesIterations) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> unit(-1, 1);
  Solver solver;
  ASSERT_TRUE(solver.init(mpc_hessian()));
  const Solver::Vec lo = Solver::Vec::Constant(-300), hi = Solver::Vec::Constant(300);
  Solver::Vec target, warm = Solver::Vec::Zero();  // target: the drifting unconstrained optimum
  for (int i = 0; i < kN; ++i) target[i] = 500 * unit(rng);
  int warm_total = 0, cold_total = 0, active_changes = 0, last_active = -1;
  for (int step = 0; step < 200; ++step) {
    SCOPED_TRACE(step);
    for (int i = 0; i < kN; ++i) target[i] += 10 * unit(rng);
    const Solver::Vec c = -(solver.hessian() * target);
    Solver::Vec cold = Solver::Vec::Zero();
    const QpStats cs = solver.solve(c, lo, hi, cold, 200);
    const QpStats ws = solver.solve(c, lo, hi, warm, 200);
    ASSERT_TRUE(cs.converged && ws.converged);
    EXPECT_TRUE(in_box(warm, lo, hi));
    cold_total += cs.iterations;
    warm_total += ws.iterations;
    const int active = ws.active_lower + ws.active_upper;
    active_changes += active != last_active;
    last_active = active;

    Solver::Vec again = warm;
    const QpStats rs = solver.solve(c, lo, hi, again, 200);
    EXPECT_TRUE(rs.converged);
    EXPECT_EQ(rs.iterations, 1);
    EXPECT_EQ(again, warm);
  }
  EXPECT_LT(warm_total, cold_total);
  EXPECT_GT(active_changes, 5);  // the active set did move during the run
  std::printf("iterations over 200 steps: warm %d, cold %d\n", warm_total, cold_total);
}

// 4. Iteration limit: the result is flagged unconverged and is still feasible.
TEST(BoxQp, BoundedIterationsStayFeasible) {
  std::mt19937 rng(99);
  int limited = 0;
  for (int k = 0; k < 100; ++k) {
    const FloatQp<kN> q = random_qp(rng, k);
    Solver solver;
    ASSERT_TRUE(solver.init(q.h));
    Solver::Vec full = Solver::Vec::Zero();
    if (solver.solve(q.c, q.lo, q.hi, full, 200).iterations < 2) continue;
    ++limited;
    for (const int max_iterations : {0, 1}) {
      Solver::Vec x = Solver::Vec::Zero();
      const QpStats stats = solver.solve(q.c, q.lo, q.hi, x, max_iterations);
      EXPECT_FALSE(stats.converged);
      EXPECT_EQ(stats.iterations, max_iterations);
      EXPECT_TRUE(in_box(x, q.lo, q.hi));
      EXPECT_EQ(stats.residual, solver.kkt_residual(q.c, q.lo, q.hi, x));
      EXPECT_GT(stats.residual, 0);
    }
  }
  EXPECT_GE(limited, 50);
}

// 5. Edge cases: a Hessian that is not positive definite, pinned variables, NaN warm starts.
TEST(BoxQp, RejectsNonPositiveDefiniteHessian) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::array<Eigen::Matrix2f, 4> bad = {
      (Eigen::Matrix2f() << 1, 0, 0, -1).finished(),  // indefinite
      (Eigen::Matrix2f() << 1, 2, 2, 4).finished(),   // singular (rank 1, exact in float)
      Eigen::Matrix2f::Zero(), (Eigen::Matrix2f() << 1, nan, nan, 1).finished()};
  for (const Eigen::Matrix2f& h : bad) {
    BoxQpSolver<2> solver;
    EXPECT_FALSE(solver.init(h));
    EXPECT_FALSE(solver.ready());
    Eigen::Vector2f x(0, 0);
    const QpStats stats = solver.solve(Eigen::Vector2f(1, 1), Eigen::Vector2f(-1, -1),
                                       Eigen::Vector2f(1, 1), x, 10);
    EXPECT_FALSE(stats.converged);
    EXPECT_EQ(stats.iterations, 0);
  }
}

// Unit-scale problems only in these two (even indices): the MPC scale trips defect (a) below.
TEST(BoxQp, EqualBoundsPinTheVariable) {
  std::mt19937 rng(5);
  for (int k = 0; k < 40; ++k) {
    SCOPED_TRACE(k);
    FloatQp<kN> q = random_qp(rng, 2 * k);
    for (const int i : {0, 3, 7, 19}) q.hi[i] = q.lo[i];  // pinned at the old lower bound
    q.lo[11] = q.hi[11] = 0.5f * (q.lo[11] + q.hi[11]);  // pinned inside the old box
    Solver solver;
    ASSERT_TRUE(solver.init(q.h));
    Solver::Vec x = Solver::Vec::Constant(0.5f);  // warm start off the pins
    const QpStats stats = solver.solve(q.c, q.lo, q.hi, x, 200);
    for (const int i : {0, 3, 7, 11, 19}) EXPECT_EQ(x[i], q.lo[i]);
    expect_optimal(solver, q, x, stats);
  }
}

TEST(BoxQp, NanWarmStartDoesNotPropagate) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  std::mt19937 rng(11);
  for (int k = 0; k < 40; ++k) {
    SCOPED_TRACE(k);
    const FloatQp<kN> q = random_qp(rng, 2 * k);
    Solver solver;
    ASSERT_TRUE(solver.init(q.h));
    Solver::Vec x = Solver::Vec::Constant(nan);
    for (int i = 0; k % 2 == 1 && i < kN; i += 3) x[i] = i % 2 ? inf : -inf;  // and some infinities
    const QpStats stats = solver.solve(q.c, q.lo, q.hi, x, 200);
    EXPECT_TRUE(x.allFinite());
    expect_optimal(solver, q, x, stats);
  }
}

// Regression cases for the two defects found while writing this suite.
// (a) The multiplier tolerance is absolute, 64 eps (1 + max|c|), so after scaling H and c by 1e-6
// (the MPC Hessian's own entries are ~1e-4) the solver stops with a wrong-signed multiplier.
TEST(BoxQp, ScaleInvariant) {
  for (const float s : {1e-6f, 1e-3f, 1.f, 1e3f}) {
    SCOPED_TRACE(s);
    const FloatQp<2> q = two_d(1, s);
    BoxQpSolver<2> solver;
    ASSERT_TRUE(solver.init(q.h));
    Eigen::Vector2f x(0.2f, -1);  // x2 starts on the wrong bound
    const QpStats stats = solver.solve(q.c, q.lo, q.hi, x, 10);
    EXPECT_NEAR(x[1], 0.84f, 1e-5);
    expect_optimal(solver, q, x, stats);
  }
}

// (b) When the blocking step length rounds to exactly 1, the full step is taken: x leaves the box.
TEST(BoxQp, FullStepStaysInBox) {
  BoxQpSolver<1> solver;
  ASSERT_TRUE(solver.init(Eigen::Matrix<Real, 1, 1>(1.f)));
  const VecF<1> c(std::nextafter(1.f, 2.f)), lo(-1.f), hi(100.f);  // optimum -c: 1 ulp below lo
  VecF<1> x(50.f);
  const QpStats stats = solver.solve(c, lo, hi, x, 10);
  EXPECT_TRUE(stats.converged);
  EXPECT_GE(x[0], lo[0]) << std::setprecision(9) << "x = " << x[0];
}

}  // namespace
}  // namespace swarm::fw
