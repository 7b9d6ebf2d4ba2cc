// Box-constrained strictly convex QP:  min 0.5 x'Hx + c'x  s.t.  lo <= x <= hi.
//
// Dual active-set method (Goldfarb-Idnani; the scheme of DAQP: a primal active-set method applied
// to the dual). H is fixed for the life of the solver (it depends only on the configuration), so
// M = H^-1 is computed once. With W the bounds held active and mu their signed multipliers
// (H x + c = E_W mu), the minimiser on W is
//     x = x_u + M_{:,W} mu,   M_WW mu = b_W - x_u_W,   x_u = -M c (the unconstrained optimum),
// so an iteration needs a solve with M_WW, whose size is the number of active bounds (a few in
// flight), never with the free block of H. Its Cholesky factor is updated when one bound enters
// (a new row, O(|W|^2)) or leaves (a row deleted and the factor restored by Givens rotations,
// O(|W|^2)); nothing is refactorised from scratch.
//
// The iterates are dual feasible (every multiplier >= 0). Each iteration either adds the bound
// the current x violates most, or, when the new subproblem would make a multiplier negative,
// steps the multipliers as far as they stay >= 0 and drops the bound whose multiplier reaches 0.
// Anti-cycling: a bound is added only when it is violated by more than rounding, and adding it
// raises the dual objective strictly; between two additions only drops happen (at most |W|), so
// no working set repeats and the method terminates (ties go to the lowest index). The cap passed
// to solve() is a backstop chosen from the measured distribution (see the README).
//
// The answer carries a certificate computed afresh from H and c. With r the KKT violation at x
// (the gradient g = Hx + c on the free components, a wrong-signed multiplier on a bound, 0 where
// the conditions hold; x exactly feasible), strong convexity gives f(x) - f* <= r'M r / 2 and so
//     |x_i - x*_i| <= sqrt(M_ii) * sqrt(r'M r)   for every i,
// a bound on the distance from the exact optimum in the variables' own units, whatever H's
// conditioning and however small the gradient of a short move block. kOptimal means that bound
// (QpStats::residual) is within the tolerance given to init(); before giving up on it the solver
// refines x on the working set and, if the fresh multipliers or bounds say so, iterates on.
//
// Warm start: the caller passes the previous solution in x. Components lying on a bound start in
// the working set, so when the active set does not change, one iteration suffices.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <limits>

#include "swarm/firmware/types.hpp"

namespace swarm::fw {

enum class QpStatus : std::uint8_t {
  kOptimal,         // certified: every component within the solver's tolerance of the optimum
  kIterationLimit,  // the cap was hit: x is the best feasible point found, not certified optimal
  kImprecise,       // every multiplier's sign and every bound hold, but float32 cannot bring the
                    // certificate's bound within the tolerance: x is the refined point, residual
                    // the bound reached
  kNotReady,        // init() failed or was never called; x untouched
  kBadInput,        // c, lo or hi holds a NaN or an infinity; x untouched
  kBadBounds,       // lo > hi for some component; x untouched
};
const char* to_string(QpStatus s);

struct QpStats {
  QpStatus status = QpStatus::kNotReady;
  std::uint16_t iterations = 0;  // subproblem solves (1 when the warm-started active set was right)
  std::uint8_t refinements = 0;  // refinement steps the certificate needed
  // Certified bound on max_i |x_i - x*_i| from the KKT violation (see kkt_residual), in the units
  // of x: <= the solver's tolerance when kOptimal.
  Real residual = 0;
  std::uint8_t active_lower = 0;
  std::uint8_t active_upper = 0;
  bool converged() const { return status == QpStatus::kOptimal; }
  // The solver refused the problem: x was left as it came.
  bool refused() const {
    return status == QpStatus::kNotReady || status == QpStatus::kBadInput ||
           status == QpStatus::kBadBounds;
  }
};

template <int N>
class BoxQpSolver {
 public:
  using Mat = Eigen::Matrix<Real, N, N>;
  using Vec = Eigen::Matrix<Real, N, 1>;

  // Factorises H and forms its inverse. `tolerance` is the distance from the exact optimum, in the
  // units of x, within which an answer is certified optimal (float32 rounding of the gradient
  // alone leaves the bound at ~0.5 input units on the MPC's Hessians, ~300 x more ill-conditioned
  // than 1). Returns false (and leaves the solver unusable) if H is not finite or not positive
  // definite or the tolerance is not positive. The problem solved is the one of H's symmetric part
  // (the same objective), which hessian() returns.
  bool init(const Mat& hessian, Real tolerance) {
    ready_ = false;
    if (!hessian.allFinite() || !(tolerance > 0)) return false;
    tolerance_ = tolerance;
    h_ = hessian;
    for (int i = 0; i < N; ++i) {
      for (int j = 0; j < i; ++j) h_(i, j) = h_(j, i) = Real(0.5) * (hessian(i, j) + hessian(j, i));
    }
    Mat l = h_;
    if (!cholesky_in_place(l, N)) return false;
    for (int j = 0; j < N; ++j) {
      Real col[N];
      for (int i = 0; i < N; ++i) col[i] = i == j ? Real(1) : Real(0);
      cholesky_solve(l, N, col);
      for (int i = 0; i < N; ++i) m_(i, j) = col[i];
    }
    // Symmetric to the last bit, so every principal block of M is too.
    for (int i = 0; i < N; ++i) {
      for (int j = 0; j < i; ++j) m_(i, j) = m_(j, i) = Real(0.5) * (m_(i, j) + m_(j, i));
    }
    Real most = 0;
    for (int i = 0; i < N; ++i) {
      if (!(m_(i, i) > Real(0))) return false;
      if (m_(i, i) > most) most = m_(i, i);
    }
    root_max_m_ii_ = std::sqrt(most);
    // Gershgorin: an upper bound on M's largest eigenvalue, for the certificate's quick test.
    Real row_max = 0;
    for (int i = 0; i < N; ++i) {
      Real row = 0;
      for (int j = 0; j < N; ++j) row += std::fabs(m_(i, j));
      if (row > row_max) row_max = row;
    }
    root_gershgorin_ = std::sqrt(row_max);
    ready_ = m_.allFinite();
    return ready_;
  }

  bool ready() const { return ready_; }
  Real tolerance() const { return tolerance_; }
  const Mat& hessian() const { return h_; }
  const Mat& inverse() const { return m_; }

  // Solves in place: x holds the warm start on entry and the solution on exit. A refused problem
  // (see QpStats::refused) leaves x as it came.
  QpStats solve(const Vec& c, const Vec& lo, const Vec& hi, Vec& x, int max_iterations) const {
    QpStats stats;
    if (!ready_) return stats;
    if (!c.allFinite() || !lo.allFinite() || !hi.allFinite()) {
      stats.status = QpStatus::kBadInput;
      return stats;
    }
    for (int i = 0; i < N; ++i) {
      if (lo[i] > hi[i]) {
        stats.status = QpStatus::kBadBounds;
        return stats;
      }
    }
    Work w;
    // The warm start, made feasible: the fallback if the cap is hit before anything better.
    Vec start;
    for (int i = 0; i < N; ++i) start[i] = x[i] == x[i] ? clamp(x[i], lo[i], hi[i]) : clamp(0, lo[i], hi[i]);
    // Unconstrained optimum with one step of iterative refinement, which recovers the accuracy
    // the explicit inverse loses on an ill-conditioned H.
    w.xu.noalias() = -(m_ * c);
    {
      const Vec r = -c - h_ * w.xu;
      w.xu.noalias() += m_ * r;
    }
    for (int i = 0; i < N; ++i) {
      if (lo[i] == hi[i]) {
        add(w, i, 0, lo[i]);
      } else if (x[i] <= lo[i]) {
        add(w, i, 1, lo[i]);
      } else if (x[i] >= hi[i]) {
        add(w, i, -1, hi[i]);
      }
    }
    // No bound in the warm start (a cold start): begin with those the unconstrained optimum
    // violates; the first iteration drops, all at once, those it does not need.
    if (w.na == 0) seed_from_unconstrained(w, lo, hi);
    Vec mu;
    Outcome outcome = Outcome::kIterate;
    while (outcome == Outcome::kIterate) {
      if (stats.iterations >= max_iterations) {
        finish_capped(c, lo, hi, start, w, x, stats);
        return stats;
      }
      ++stats.iterations;
      subproblem(w, mu);
      // Dual step: as far as every multiplier stays >= 0.
      Real alpha = 1;
      int block = -1;
      for (int k = 0; k < w.na; ++k) {
        if (w.sign[k] == 0) continue;
        const Real target = Real(w.sign[k]) * mu[k];
        if (target < 0) {
          const Real a = w.lambda[k] / (w.lambda[k] - target);
          if (a < alpha || (a == alpha && block >= 0 && w.idx[k] < w.idx[block])) {
            alpha = a;
            block = k;
          }
        }
      }
      if (block >= 0) {
        if (alpha == 0) {
          // The multipliers cannot move: every bound whose multiplier is 0 and would turn negative
          // is dropped at once (the point stays; only the working set at it changes). This is
          // how a warm start sheds the bounds it no longer needs, in one iteration.
          for (int k = w.na - 1; k >= 0; --k) {
            if (w.sign[k] != 0 && w.lambda[k] == 0 && Real(w.sign[k]) * mu[k] < 0) remove(w, k);
          }
          continue;
        }
        for (int k = 0; k < w.na; ++k) {
          if (w.sign[k] != 0) w.lambda[k] += alpha * (Real(w.sign[k]) * mu[k] - w.lambda[k]);
        }
        remove(w, block);
        continue;
      }
      for (int k = 0; k < w.na; ++k) w.lambda[k] = w.sign[k] == 0 ? mu[k] : Real(w.sign[k]) * mu[k];
      primal(w, mu, x);
      const int j = most_violated(w, lo, hi, x);
      if (j >= 0) {
        const bool below = x[j] < lo[j];
        if (!add(w, j, below ? 1 : -1, below ? lo[j] : hi[j])) {
          // M_WW would not be positive definite in float: nothing more can be resolved.
          finish_capped(c, lo, hi, start, w, x, stats);
          return stats;
        }
        continue;
      }
      outcome = certify(c, lo, hi, w, x, stats);
    }
    stats.status = outcome == Outcome::kCertified ? QpStatus::kOptimal : QpStatus::kImprecise;
    count_active(lo, hi, x, stats);
    return stats;
  }

  // The certificate's bound on max_i |x_i - x*_i| at a point x: sqrt(max_i M_ii) sqrt(r'M r),
  // r_i = g_i if lo_i < x_i < hi_i, min(0, g_i) at lo_i, max(0, g_i) at hi_i, 0 if lo_i = hi_i
  // (g = Hx + c). Infinite if x is outside the box or not finite.
  Real kkt_residual(const Vec& c, const Vec& lo, const Vec& hi, const Vec& x) const {
    Vec g;
    return certificate(c, lo, hi, x, g, nullptr, nullptr);
  }

 private:
  // The working set, in factor order, and the Cholesky factor of M_WW.
  struct Work {
    int na = 0;
    int idx[N];           // variable of each active bound
    std::int8_t sign[N];  // +1 at its lower bound, -1 at its upper, 0 pinned (lo = hi)
    Real bound[N];
    Real lambda[N];       // current multipliers (>= 0; signed for a pinned variable)
    std::int8_t pos[N];   // factor position of each variable, -1 free
    Mat l;                // lower triangle: L L' = M_WW
    Real y[N];            // L y = b_W - x_u_W, kept up to date as bounds enter and leave
    Vec xu;
    Work() {
      for (int i = 0; i < N; ++i) pos[i] = -1;
    }
  };

  static constexpr Real kEps = std::numeric_limits<Real>::epsilon();
  enum class Outcome : std::uint8_t { kIterate, kCertified, kImprecise };
  // Refinement steps before the certificate is given up as unreachable on this working set.
  static constexpr int kMaxRefinements = 4;

  // Appends bound (i, sign, b) to the working set with a zero multiplier (w.xu must be current).
  // False if M_WW would lose positive definiteness to rounding (the set is then left as it was).
  bool add(Work& w, int i, int sign, Real b) const {
    const int k = w.na;
    Real d = m_(i, i);
    for (int a = 0; a < k; ++a) {
      Real s = m_(w.idx[a], i);
      for (int q = 0; q < a; ++q) s -= w.l(a, q) * w.l(k, q);
      s /= w.l(a, a);
      w.l(k, a) = s;
      d -= s * s;
    }
    if (!(d > Real(64) * kEps * m_(i, i))) return false;
    w.l(k, k) = std::sqrt(d);
    Real yk = b - w.xu[i];
    for (int q = 0; q < k; ++q) yk -= w.l(k, q) * w.y[q];
    w.y[k] = yk / w.l(k, k);
    w.idx[k] = i;
    w.sign[k] = static_cast<std::int8_t>(sign);
    w.bound[k] = b;
    w.lambda[k] = 0;
    w.pos[i] = static_cast<std::int8_t>(k);
    ++w.na;
    return true;
  }

  // Adds, with zero multipliers, the bounds the unconstrained optimum violates (free ones only).
  void seed_from_unconstrained(Work& w, const Vec& lo, const Vec& hi) const {
    for (int i = 0; i < N; ++i) {
      if (w.pos[i] >= 0) continue;
      if (w.xu[i] < lo[i]) add(w, i, 1, lo[i]);
      else if (w.xu[i] > hi[i]) add(w, i, -1, hi[i]);
    }
  }

  // Drops the bound at factor position k: its row leaves L, and Givens rotations from the right
  // restore the lower-triangular form of the rows below it.
  static void remove(Work& w, int k) {
    w.pos[w.idx[k]] = -1;
    const int n = w.na - 1;
    for (int r = k; r < n; ++r) {
      for (int q = 0; q <= r + 1; ++q) w.l(r, q) = w.l(r + 1, q);
      w.idx[r] = w.idx[r + 1];
      w.sign[r] = w.sign[r + 1];
      w.bound[r] = w.bound[r + 1];
      w.lambda[r] = w.lambda[r + 1];
      w.pos[w.idx[r]] = static_cast<std::int8_t>(r);
    }
    for (int q = k; q < n; ++q) {
      const Real a = w.l(q, q), b = w.l(q, q + 1);
      const Real rho = std::sqrt(a * a + b * b);
      const Real cs = a / rho, sn = b / rho;
      for (int r = q; r < n; ++r) {
        const Real u = w.l(r, q), v = w.l(r, q + 1);
        w.l(r, q) = cs * u + sn * v;
        w.l(r, q + 1) = cs * v - sn * u;
      }
      w.l(q, q + 1) = 0;
      // (L G)(G' y) = L y: y turns with the columns, and its last entry drops with the last one.
      const Real u = w.y[q], v = w.y[q + 1];
      w.y[q] = cs * u + sn * v;
      w.y[q + 1] = cs * v - sn * u;
    }
    w.na = n;
  }

  // mu solving M_WW mu = b_W - x_u_W: L' mu = y.
  static void subproblem(const Work& w, Vec& mu) {
    for (int k = w.na - 1; k >= 0; --k) {
      Real s = w.y[k];
      for (int q = k + 1; q < w.na; ++q) s -= w.l(q, k) * mu[q];
      mu[k] = s / w.l(k, k);
    }
  }

  // y afresh, after x_u changed.
  static void forward(Work& w) {
    for (int k = 0; k < w.na; ++k) {
      Real s = w.bound[k] - w.xu[w.idx[k]];
      for (int q = 0; q < k; ++q) s -= w.l(k, q) * w.y[q];
      w.y[k] = s / w.l(k, k);
    }
  }

  static void triangular_solves(const Work& w, Vec& v) {
    for (int k = 0; k < w.na; ++k) {
      Real s = v[k];
      for (int q = 0; q < k; ++q) s -= w.l(k, q) * v[q];
      v[k] = s / w.l(k, k);
    }
    for (int k = w.na - 1; k >= 0; --k) {
      Real s = v[k];
      for (int q = k + 1; q < w.na; ++q) s -= w.l(q, k) * v[q];
      v[k] = s / w.l(k, k);
    }
  }

  // x = x_u + M_{:,W} mu, the active components exactly on their bounds.
  void primal(const Work& w, const Vec& mu, Vec& x) const {
    if (2 * w.na <= N) {
      x = w.xu;
      for (int k = 0; k < w.na; ++k) x.noalias() += mu[k] * m_.col(w.idx[k]);
    } else {
      // Most bounds active: only the few free components need computing.
      for (int i = 0; i < N; ++i) {
        if (w.pos[i] >= 0) continue;
        Real v = w.xu[i];
        for (int k = 0; k < w.na; ++k) v += mu[k] * m_(i, w.idx[k]);
        x[i] = v;
      }
    }
    for (int k = 0; k < w.na; ++k) x[w.idx[k]] = w.bound[k];
  }

  // The free component whose bound x violates by more than rounding, most by the dual objective's
  // measure (violation^2 / M_jj); -1 if none.
  int most_violated(const Work& w, const Vec& lo, const Vec& hi, const Vec& x) const {
    int j = -1;
    Real worst = 0;
    for (int i = 0; i < N; ++i) {
      if (w.pos[i] >= 0) continue;
      Real v = 0;
      if (x[i] < lo[i]) v = lo[i] - x[i];
      else if (x[i] > hi[i]) v = x[i] - hi[i];
      if (!(v > Real(16) * kEps * (std::fabs(w.xu[i]) + std::fabs(x[i])))) continue;
      const Real measure = v * v / m_(i, i);
      if (measure > worst) {
        worst = measure;
        j = i;
      }
    }
    return j;
  }

  // The certificate. Computes the KKT violation afresh from H and c and, while only stationarity
  // on the free set falls short, refines x on the working set: kCertified when the bound is within
  // the tolerance, kImprecise when refinement stops gaining on it. Otherwise the fresh gradient
  // decides the next working set as the dual loop would (a free component out of the box enters,
  // or the bound with a wrong-signed multiplier leaves), the dual iterate is brought up to the
  // refined x, and kIterate is returned.
  Outcome certify(const Vec& c, const Vec& lo, const Vec& hi, Work& w, Vec& x, QpStats& stats) const {
    Real previous = std::numeric_limits<Real>::infinity();
    for (;;) {
      int enter = -1;
      Real worst_out = 0;
      for (int i = 0; i < N; ++i) {
        if (w.pos[i] >= 0) continue;
        const Real v = x[i] < lo[i] ? lo[i] - x[i] : (x[i] > hi[i] ? x[i] - hi[i] : Real(0));
        if (v > Real(16) * kEps * (std::fabs(w.xu[i]) + std::fabs(x[i])) && v * v / m_(i, i) > worst_out) {
          worst_out = v * v / m_(i, i);
          enter = i;
        }
      }
      if (enter >= 0) {
        const bool below = x[enter] < lo[enter];
        const Vec g = h_ * x + c;
        if (add(w, enter, below ? 1 : -1, below ? lo[enter] : hi[enter])) restart_dual(w, x, g);
        return Outcome::kIterate;
      }
      for (int i = 0; i < N; ++i) {
        if (w.pos[i] < 0) x[i] = clamp(x[i], lo[i], hi[i]);
      }
      Vec g;
      int leave = -1;
      stats.residual = certificate(c, lo, hi, x, g, &w, &leave);
      if (stats.residual <= tolerance_) return Outcome::kCertified;
      if (leave >= 0) {
        remove(w, w.pos[leave]);
        restart_dual(w, x, g);
        return Outcome::kIterate;
      }
      if (stats.refinements >= kMaxRefinements || !(stats.residual < Real(0.5) * previous)) {
        return Outcome::kImprecise;
      }
      previous = stats.residual;
      ++stats.refinements;
      refine(w, g, x);
    }
  }

  // x_F += d_F, the minimiser of 0.5 d'Hd + g'd with d_W = 0: H_FF d_F = -g_F. Solved on whichever
  // side is smaller: the free block of H directly (few free components: the range-space formula
  // would lose them to cancellation), or d = -M g + M_{:,W} t with M_WW t = (M g)_W.
  void refine(const Work& w, const Vec& g, Vec& x) const {
    const int nf = N - w.na;
    if (nf == 0) return;
    if (nf <= w.na) {
      int free_idx[N];
      int n = 0;
      for (int i = 0; i < N; ++i) {
        if (w.pos[i] < 0) free_idx[n++] = i;
      }
      Mat sub;
      Real b[N];
      for (int a = 0; a < n; ++a) {
        b[a] = -g[free_idx[a]];
        for (int q = 0; q <= a; ++q) sub(a, q) = h_(free_idx[a], free_idx[q]);
      }
      if (!cholesky_in_place(sub, n)) return;
      cholesky_solve(sub, n, b);
      for (int a = 0; a < n; ++a) x[free_idx[a]] += b[a];
      return;
    }
    const Vec mg = m_ * g;
    Vec t;
    for (int k = 0; k < w.na; ++k) t[k] = mg[w.idx[k]];
    triangular_solves(w, t);
    Vec d = -mg;
    for (int k = 0; k < w.na; ++k) d.noalias() += t[k] * m_.col(w.idx[k]);
    for (int i = 0; i < N; ++i) {
      if (w.pos[i] < 0) x[i] += d[i];
    }
  }

  // Brings the dual iterate to x: x_u = x - M g (exact for any x, as H x + c = g), multipliers
  // from g clipped to stay dual feasible.
  void restart_dual(Work& w, const Vec& x, const Vec& g) const {
    w.xu = x;
    w.xu.noalias() -= m_ * g;
    forward(w);
    for (int k = 0; k < w.na; ++k) {
      const Real gi = g[w.idx[k]];
      const Real lambda = w.sign[k] == 0 ? gi : Real(w.sign[k]) * gi;
      w.lambda[k] = w.sign[k] == 0 || lambda > 0 ? lambda : Real(0);
    }
  }

  // The cap was hit: the better of the warm start and the current iterate projected on the box.
  void finish_capped(const Vec& c, const Vec& lo, const Vec& hi, const Vec& start, const Work& w,
                     Vec& x, QpStats& stats) const {
    Vec mu;
    subproblem(w, mu);
    primal(w, mu, x);
    for (int i = 0; i < N; ++i) x[i] = x[i] == x[i] ? clamp(x[i], lo[i], hi[i]) : start[i];
    if (objective(c, start) < objective(c, x)) x = start;
    stats.status = QpStatus::kIterationLimit;
    stats.residual = kkt_residual(c, lo, hi, x);
    count_active(lo, hi, x, stats);
  }

  Real objective(const Vec& c, const Vec& x) const { return Real(0.5) * x.dot(h_ * x) + c.dot(x); }

  static void count_active(const Vec& lo, const Vec& hi, const Vec& x, QpStats& stats) {
    stats.active_lower = stats.active_upper = 0;
    for (int i = 0; i < N; ++i) {
      if (x[i] <= lo[i]) ++stats.active_lower;
      else if (x[i] >= hi[i]) ++stats.active_upper;
    }
  }

  // kkt_residual, also giving g = Hx + c and, with a working set, the variable of its bound with
  // a wrong-signed multiplier that weighs most in the bound (-1 if none).
  Real certificate(const Vec& c, const Vec& lo, const Vec& hi, const Vec& x, Vec& g,
                   const Work* w, int* leave) const {
    if (leave != nullptr) *leave = -1;
    for (int i = 0; i < N; ++i) {
      if (!(x[i] >= lo[i] && x[i] <= hi[i])) return std::numeric_limits<Real>::infinity();
    }
    g.noalias() = h_ * x;
    g += c;
    Vec r;
    Real heaviest = 0;
    for (int i = 0; i < N; ++i) {
      const Real gi = g[i];
      bool wrong_sign = false;
      if (lo[i] == hi[i]) {
        r[i] = 0;
      } else if (x[i] == lo[i]) {
        wrong_sign = gi < 0;
        r[i] = wrong_sign ? gi : Real(0);
      } else if (x[i] == hi[i]) {
        wrong_sign = gi > 0;
        r[i] = wrong_sign ? gi : Real(0);
      } else {
        r[i] = gi;
      }
      if (wrong_sign && w != nullptr && leave != nullptr && w->pos[i] >= 0 &&
          gi * gi * m_(i, i) > heaviest) {
        heaviest = gi * gi * m_(i, i);
        *leave = i;
      }
    }
    // r'M r <= lambda_max(M) |r|^2: when that already certifies, the product with M is not needed.
    const Real rr = r.squaredNorm();
    if (rr == 0) return 0;
    const Real quick = root_max_m_ii_ * root_gershgorin_ * std::sqrt(rr);
    if (quick <= tolerance_) return quick;
    const Real q = r.dot(m_ * r);
    return q > 0 ? root_max_m_ii_ * std::sqrt(q) : Real(0);
  }

  // In-place Cholesky of the leading n x n block (lower triangle holds L). False if not PD.
  static bool cholesky_in_place(Mat& a, int n) {
    for (int j = 0; j < n; ++j) {
      Real d = a(j, j);
      for (int k = 0; k < j; ++k) d -= a(j, k) * a(j, k);
      if (!(d > Real(0))) return false;
      d = std::sqrt(d);
      a(j, j) = d;
      for (int i = j + 1; i < n; ++i) {
        Real s = a(i, j);
        for (int k = 0; k < j; ++k) s -= a(i, k) * a(j, k);
        a(i, j) = s / d;
      }
    }
    return true;
  }

  // Solves L L' z = b in place for the leading n x n block.
  static void cholesky_solve(const Mat& l, int n, Real* b) {
    for (int i = 0; i < n; ++i) {
      Real s = b[i];
      for (int k = 0; k < i; ++k) s -= l(i, k) * b[k];
      b[i] = s / l(i, i);
    }
    for (int i = n - 1; i >= 0; --i) {
      Real s = b[i];
      for (int k = i + 1; k < n; ++k) s -= l(k, i) * b[k];
      b[i] = s / l(i, i);
    }
  }

  Mat h_ = Mat::Identity();
  Mat m_ = Mat::Identity();
  Real root_max_m_ii_ = 1;
  Real root_gershgorin_ = 1;
  Real tolerance_ = 1;
  bool ready_ = false;
};

}  // namespace swarm::fw
