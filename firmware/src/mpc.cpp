#include "swarm/firmware/mpc.hpp"

namespace swarm::fw {

const char* to_string(MpcBuildError e) {
  switch (e) {
    case MpcBuildError::kNone: return "ok";
    case MpcBuildError::kBadHorizon: return "horizon_steps must be 1..200";
    case MpcBuildError::kBadBlocks: return "move blocks must be 1..20 positive lengths adding up to the horizon";
    case MpcBuildError::kBadWeights: return "weights must be finite, Q and S >= 0, P > 0";
    case MpcBuildError::kBadBounds: return "input_min must be below input_max";
    case MpcBuildError::kBadTolerance: return "the QP's tolerance must be positive";
    case MpcBuildError::kNotPositiveDefinite:
      return "QP Hessian is not positive definite in float32: raise input_weight or check the model";
  }
  return "unknown";
}

const char* to_string(MpcFallback f) {
  switch (f) {
    case MpcFallback::kNone: return "none";
    case MpcFallback::kShiftedPlan: return "shifted plan";
    case MpcFallback::kSteadyInput: return "steady input";
  }
  return "unknown";
}

namespace {

// Position response to a unit input held from step 0: s[m] = e1' A^m B, the impulse response, and
// its running sum.
void impulse_sums(const AxisModel& model, Real* cumulative) {
  Eigen::Matrix<Real, 1, kStates> row = Eigen::Matrix<Real, 1, kStates>::Zero();
  row[kPos] = 1;
  Real sum = 0;
  for (int m = 0; m < kHorizon; ++m) {
    sum += row.dot(model.b);
    cumulative[m] = sum;
    row = row * model.a;
  }
}

// p_{i+1} = sum_{k<=i} s[i-k] u_k; block j covers input steps [block_start[j], block_start[j+1]).
Real g_entry(const Real* cumulative, const int* block_start, int i, int j) {
  const int start = block_start[j];
  const int last = block_start[j + 1] < i + 1 ? block_start[j + 1] : i + 1;
  if (last <= start) return 0;
  return cumulative[i - start] - ((i - last >= 0) ? cumulative[i - last] : Real(0));
}

bool finite(Real v) { return v == v && v - v == 0; }

}  // namespace

Real MpcTables::block_response(const AxisModel& model, const MpcConfig& config, int i, int j) {
  Real cumulative[kHorizon];
  impulse_sums(model, cumulative);
  int block_start[kBlocks + 1] = {};
  for (int b = 0; b < config.block_count; ++b) {
    block_start[b + 1] = block_start[b] + config.block_lengths[b];
  }
  return g_entry(cumulative, block_start, i, j);
}

MpcBuildError MpcTables::build(const AxisModel& model, const MpcConfig& config) {
  if (config.horizon_steps < 1 || config.horizon_steps > kHorizon) return MpcBuildError::kBadHorizon;
  if (config.block_count < 1 || config.block_count > kBlocks) return MpcBuildError::kBadBlocks;
  int total = 0;
  for (int j = 0; j < config.block_count; ++j) {
    if (config.block_lengths[j] < 1) return MpcBuildError::kBadBlocks;
    total += config.block_lengths[j];
  }
  if (total != config.horizon_steps) return MpcBuildError::kBadBlocks;
  if (!finite(config.position_weight) || !finite(config.terminal_weight) ||
      !finite(config.input_weight) || config.position_weight < 0 || config.terminal_weight < 0 ||
      !(config.input_weight > 0)) {
    return MpcBuildError::kBadWeights;
  }
  if (!finite(config.input_min) || !finite(config.input_max) ||
      !(config.input_min < config.input_max)) {
    return MpcBuildError::kBadBounds;
  }
  if (!finite(config.qp_tolerance) || !(config.qp_tolerance > 0)) return MpcBuildError::kBadTolerance;
  horizon_steps = config.horizon_steps;
  block_count = config.block_count;
  max_iterations = config.max_iterations;

  Real cumulative[kHorizon];
  impulse_sums(model, cumulative);
  for (int j = 0; j <= kBlocks; ++j) block_start[j] = 0;
  for (int j = 0; j < block_count; ++j) block_start[j + 1] = block_start[j] + config.block_lengths[j];

  // Augmented free response: x_aug = (x, 1), A_aug = [A d; 0 1].
  Eigen::Matrix<Real, kAugStates, kAugStates> a_aug = Eigen::Matrix<Real, kAugStates, kAugStates>::Zero();
  a_aug.topLeftCorner<kStates, kStates>() = model.a;
  a_aug.topRightCorner<kStates, 1>() = model.d;
  a_aug(kStates, kStates) = 1;
  Eigen::Matrix<Real, 1, kAugStates> phi = Eigen::Matrix<Real, 1, kAugStates>::Zero();
  phi[kPos] = 1;

  gw.setZero();
  f.setZero();
  Eigen::Matrix<Real, kBlocks, kBlocks> h = Eigen::Matrix<Real, kBlocks, kBlocks>::Zero();
  BlockVec g_row;
  for (int i = 0; i < kHorizon; ++i) {
    phi = phi * a_aug;  // position row of A_aug^(i+1)
    if (i >= horizon_steps) continue;
    const Real w = (i == horizon_steps - 1) ? config.terminal_weight : config.position_weight;
    g_row.setZero();
    for (int j = 0; j < block_count; ++j) g_row[j] = g_entry(cumulative, block_start, i, j);
    gw.col(i) = w * g_row;
    f.noalias() += (w * g_row) * phi;
    h.noalias() += (w * g_row) * g_row.transpose();
  }
  // The input is penalised as its deviation from the input that cancels the estimated disturbance
  // (and gravity): u_ss = k' x_aug. Penalising u itself would trade a steady position error for a
  // smaller input, so the disturbance state alone would not make tracking offset-free.
  const Real per_accel = (Real(1) - model.params.lag_pole) / model.params.input_gain;
  steady_input.setZero();
  steady_input[kAccDisturbance] = -per_accel;
  steady_input[kStates] = -model.params.accel_offset_m_s2 * per_accel;
  for (int j = 0; j < kBlocks; ++j) {
    if (j < block_count) {
      h(j, j) += config.input_weight * Real(config.block_lengths[j]);
      f.row(j) -= config.input_weight * Real(config.block_lengths[j]) * steady_input;
      lower[j] = config.input_min;
      upper[j] = config.input_max;
    } else {
      // Unused decision variables: pinned at zero, decoupled from the rest.
      h(j, j) = 1;
      lower[j] = 0;
      upper[j] = 0;
    }
  }
  if (!qp.init(h, config.qp_tolerance)) return MpcBuildError::kNotPositiveDefinite;
  return MpcBuildError::kNone;
}

BlockVec AxisMpc::linear_term(const MpcTables& tables, const StateVec& x,
                              const HorizonVec& reference) {
  Eigen::Matrix<Real, kAugStates, 1> xa;
  xa.head<kStates>() = x;
  xa[kStates] = 1;
  BlockVec c = tables.f * xa;
  c.noalias() -= tables.gw * reference;
  return c;
}

MpcSolution AxisMpc::solve(const MpcTables& tables, const StateVec& x, const HorizonVec& reference) {
  const BlockVec c = linear_term(tables, x, reference);
  const QpStats qp = tables.qp.solve(c, tables.lower, tables.upper, plan_, tables.max_iterations);
  if (qp.refused()) return fall_back(tables, x, qp);
  stale_steps_ = 0;
  MpcSolution out;
  out.qp = qp;
  out.input = plan_[0];
  return out;
}

MpcSolution AxisMpc::fall_back(const MpcTables& tables, const StateVec& x, QpStats qp) {
  MpcSolution out;
  out.qp = qp;
  const Real lo = tables.lower[0], hi = tables.upper[0];
  const bool box_usable = lo <= hi;  // false with a NaN bound too
  bool plan_usable = box_usable && stale_steps_ < tables.horizon_steps && plan_.allFinite();
  for (int j = 0; plan_usable && j < tables.block_count; ++j) {
    plan_usable = plan_[j] >= tables.lower[j] && plan_[j] <= tables.upper[j];
  }
  if (plan_usable) {
    // One control step later, block j starts where step block_start[j] + 1 of the old plan was.
    BlockVec shifted = plan_;
    int from = 0;
    for (int j = 0; j < tables.block_count; ++j) {
      const int step = tables.block_start[j] + 1;
      while (from + 1 < tables.block_count && tables.block_start[from + 1] <= step) ++from;
      shifted[j] = plan_[from];
    }
    plan_ = shifted;
    ++stale_steps_;
    out.input = plan_[0];
    out.fallback = MpcFallback::kShiftedPlan;
    return out;
  }
  // The disturbance-cancelling input; without a finite disturbance estimate, the constant part
  // (gravity) alone.
  Real u = tables.steady_input[kAccDisturbance] * x[kAccDisturbance] + tables.steady_input[kStates];
  if (!finite(u)) u = tables.steady_input[kStates];
  if (!finite(u) || !box_usable) u = 0;
  if (box_usable) u = clamp(u, lo, hi);
  out.input = u;
  out.fallback = MpcFallback::kSteadyInput;
  plan_.setConstant(u);
  stale_steps_ = tables.horizon_steps;  // a constant is no plan: the next fallback recomputes u
  return out;
}

}  // namespace swarm::fw
