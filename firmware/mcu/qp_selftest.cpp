// MCU self-test of the box QP, run under QEMU (netduinoplus2, -icount shift=0, semihosting): every
// QP of the corpus (qp_corpus_image.hpp; path given with -append) solved from its recorded warm
// start with the flight cap, and random saturating problems on the same Hessians (the bench's
// sweep, smaller), each timed with SysTick in instructions. Prints one JSON line with the figures
// (integers: instructions, iterations, counts; residuals in 1e-6 input units) and exits 0 when
// the run completed; the host test (tests/mcu/mcu_qp_test.cpp) judges the figures.
#include <algorithm>
#include <cstdint>
#include <cstring>

#include "board.hpp"
#include "qp_corpus_image.hpp"
#include "semihosting.hpp"
#include "swarm/firmware/box_qp.hpp"
#include "swarm/firmware/mpc.hpp"

namespace {

using namespace swarm;
namespace sh = mcu::semihosting;
constexpr int kN = fw::kBlocks;
using Solver = fw::BoxQpSolver<kN>;
constexpr int kMaxInstances = 2048;
constexpr int kSweepPerKind = 2000;

struct Kind {
  Solver solver;
  Solver::Vec lo, hi;
};

// Static, not on the stack: the solvers hold two 20x20 matrices each.
Kind g_kinds[mcu::qp_image::kMaxKinds];
std::uint32_t g_common[kMaxInstances], g_constrained[kMaxInstances];

// A small JSON writer onto a fixed buffer: integers only.
class Line {
 public:
  void text(const char* s) {
    while (*s != '\0' && n_ + 1 < sizeof buf_) buf_[n_++] = *s++;
    buf_[n_] = '\0';
  }
  void number(std::int64_t v) {
    char digits[24];
    int k = 0;
    const bool negative = v < 0;
    std::uint64_t u = negative ? static_cast<std::uint64_t>(-v) : static_cast<std::uint64_t>(v);
    do {
      digits[k++] = static_cast<char>('0' + u % 10);
      u /= 10;
    } while (u != 0);
    if (negative) digits[k++] = '-';
    char out[24];
    for (int i = 0; i < k; ++i) out[i] = digits[k - 1 - i];
    out[k] = '\0';
    text(out);
  }
  void field(const char* key, std::int64_t v, bool last = false) {
    text("\"");
    text(key);
    text("\":");
    number(v);
    if (!last) text(",");
  }
  const char* str() const { return buf_; }

 private:
  char buf_[1024] = {};
  std::size_t n_ = 0;
};

bool read_u32(int file, std::uint32_t& v) { return sh::read(file, &v, 4); }

bool read_floats(int file, float* v, int n) { return sh::read(file, v, static_cast<std::size_t>(n) * 4); }

struct Distribution {
  std::uint32_t median = 0, p99 = 0, max = 0;
};

Distribution distribution(std::uint32_t* v, int n) {
  Distribution d;
  if (n == 0) return d;
  std::sort(v, v + n);
  d.median = v[n / 2];
  d.p99 = v[(99 * (n - 1)) / 100];
  d.max = v[n - 1];
  return d;
}

void fields(Line& line, const char* prefix, const Distribution& d) {
  char key[48];
  const char* names[3] = {"_median", "_p99", "_max"};
  const std::uint32_t values[3] = {d.median, d.p99, d.max};
  for (int i = 0; i < 3; ++i) {
    std::strcpy(key, prefix);
    std::strcat(key, names[i]);
    line.field(key, values[i]);
  }
}

// Park-Miller: deterministic, no library.
struct Random {
  std::uint32_t state = 1;
  float unit() {  // in [-1, 1)
    state = static_cast<std::uint32_t>((static_cast<std::uint64_t>(state) * 48271u) % 2147483647u);
    return static_cast<float>(state) / 1073741823.5f - 1.0f;
  }
};

// A loop of exactly 2 instructions an iteration plus 3 around it, timed like the solves: the test
// checks SysTick's conversion to instructions against it.
constexpr std::uint32_t kCalibrationLoops = 100000;
std::uint32_t calibration() {
  std::uint32_t counter = kCalibrationLoops;
  const std::uint32_t t0 = mcu::SysTick::now();
  asm volatile(
      "1: subs %0, %0, #1\n"
      "   bne 1b\n"
      : "+r"(counter)
      :
      : "cc");
  const std::uint32_t t1 = mcu::SysTick::now();
  return mcu::instructions(mcu::SysTick::elapsed(t0, t1));
}

int fail(const char* what) {
  sh::write("qp_selftest: ");
  sh::write(what);
  sh::write("\n");
  return 1;
}

}  // namespace

extern "C" int app_main() {
  mcu::SysTick::start_free_running();
  char cmdline[256];
  if (!sh::command_line(cmdline, sizeof cmdline)) return fail("no corpus path (pass it with -append)");
  // QEMU's command line is the kernel's path, then what -append gave: the corpus is the last word.
  const char* path = cmdline;
  for (const char* p = cmdline; *p != '\0'; ++p) {
    if (*p == ' ' && p[1] != '\0' && p[1] != ' ') path = p + 1;
  }
  const int file = sh::open_read(path);
  if (file < 0) {
    sh::write(path);
    sh::write(": ");
    return fail("cannot open the corpus");
  }
  std::uint32_t magic = 0, n = 0, kinds = 0, instances = 0;
  if (!read_u32(file, magic) || !read_u32(file, n) || !read_u32(file, kinds) || !read_u32(file, instances) ||
      magic != mcu::qp_image::kMagic || n != kN || kinds == 0 || kinds > mcu::qp_image::kMaxKinds ||
      instances > kMaxInstances) {
    return fail("not a QP corpus image of this size");
  }
  for (std::uint32_t k = 0; k < kinds; ++k) {
    float h[kN * kN];
    Kind& kind = g_kinds[k];
    if (!read_floats(file, h, kN * kN) || !read_floats(file, kind.lo.data(), kN) ||
        !read_floats(file, kind.hi.data(), kN)) {
      return fail("corpus ends inside a Hessian");
    }
    Solver::Mat m;
    for (int i = 0; i < kN; ++i)
      for (int j = 0; j < kN; ++j) m(i, j) = h[i * kN + j];
    if (!kind.solver.init(m, fw::MpcConfig{}.qp_tolerance)) return fail("a corpus Hessian is not positive definite");
  }

  int common = 0, constrained = 0, optimal = 0, max_iterations = 0;
  std::int64_t residual_max = 0;
  std::uint32_t per_iteration_max = 0;
  for (std::uint32_t q = 0; q < instances; ++q) {
    std::uint32_t kind_index = 0;
    Solver::Vec c, warm;
    if (!read_u32(file, kind_index) || kind_index >= kinds || !read_floats(file, c.data(), kN) ||
        !read_floats(file, warm.data(), kN)) {
      return fail("corpus ends inside an instance, or names an unknown kind");
    }
    const Kind& kind = g_kinds[kind_index];
    Solver::Vec x = warm;
    const std::uint32_t t0 = mcu::SysTick::now();
    const fw::QpStats stats = kind.solver.solve(c, kind.lo, kind.hi, x, fw::kDefaultQpIterationCap);
    const std::uint32_t t1 = mcu::SysTick::now();
    const std::uint32_t cost = mcu::instructions(mcu::SysTick::elapsed(t0, t1));
    optimal += stats.converged();
    max_iterations = std::max(max_iterations, int{stats.iterations});
    residual_max = std::max(residual_max, static_cast<std::int64_t>(stats.residual * 1e6f));
    if (stats.iterations > 1) per_iteration_max = std::max(per_iteration_max, cost / stats.iterations);
    if (stats.active_lower + stats.active_upper == 0 && stats.iterations == 1) {
      g_common[common++] = cost;
    } else {
      g_constrained[constrained++] = cost;
    }
  }
  sh::close(file);

  // Random saturating problems: optimum 1x to 100x the box's half-width beyond its centre, half
  // from a cold start, half from a random feasible warm start.
  Random rng;
  int sweep = 0, sweep_optimal = 0, sweep_max_iterations = 0;
  std::uint32_t sweep_max = 0;
  int histogram[fw::kDefaultQpIterationCap + 1] = {};
  const float reaches[] = {1, 2, 3, 5, 10, 100};
  for (std::uint32_t k = 0; k < kinds; ++k) {
    const Kind& kind = g_kinds[k];
    const Solver::Vec mid = 0.5f * (kind.lo + kind.hi), half = 0.5f * (kind.hi - kind.lo);
    for (int p = 0; p < kSweepPerKind; ++p) {
      Solver::Vec x0, x;
      for (int i = 0; i < kN; ++i) x0[i] = mid[i] + reaches[p % 6] * half[i] * rng.unit();
      const Solver::Vec c = -(kind.solver.hessian() * x0);
      for (int i = 0; i < kN; ++i) {
        x[i] = p % 2 ? fw::clamp(mid[i] + 1.2f * half[i] * rng.unit(), kind.lo[i], kind.hi[i]) : 0.0f;
      }
      const std::uint32_t t0 = mcu::SysTick::now();
      const fw::QpStats stats = kind.solver.solve(c, kind.lo, kind.hi, x, fw::kDefaultQpIterationCap);
      const std::uint32_t t1 = mcu::SysTick::now();
      const std::uint32_t cost = mcu::instructions(mcu::SysTick::elapsed(t0, t1));
      ++sweep;
      sweep_optimal += stats.converged();
      sweep_max_iterations = std::max(sweep_max_iterations, int{stats.iterations});
      sweep_max = std::max(sweep_max, cost);
      if (stats.iterations > 1) per_iteration_max = std::max(per_iteration_max, cost / stats.iterations);
      ++histogram[std::min(int{stats.iterations}, fw::kDefaultQpIterationCap)];
    }
  }
  int seen = 0, sweep_p99 = 0;
  for (int it = 0; it <= fw::kDefaultQpIterationCap; ++it) {
    seen += histogram[it];
    if (sweep_p99 == 0 && seen * 100 >= sweep * 99) sweep_p99 = it;
  }

  Line line;
  line.text("{");
  line.field("instances", instances);
  line.field("optimal", optimal);
  line.field("max_iterations", max_iterations);
  line.field("residual_max_micro", residual_max);
  line.field("common", common);
  fields(line, "common_instructions", distribution(g_common, common));
  line.field("constrained", constrained);
  fields(line, "constrained_instructions", distribution(g_constrained, constrained));
  line.field("sweep", sweep);
  line.field("sweep_optimal", sweep_optimal);
  line.field("sweep_iterations_p99", sweep_p99);
  line.field("sweep_iterations_max", sweep_max_iterations);
  line.field("sweep_instructions_max", sweep_max);
  line.field("per_iteration_instructions_max", per_iteration_max);
  line.field("cap", fw::kDefaultQpIterationCap);
  line.field("calibration_expected", 2 * kCalibrationLoops);
  line.field("calibration_measured", calibration());
  line.field("stack_bytes", mcu::stack_size() - mcu::stack_untouched());
  line.field("stack_size", mcu::stack_size(), true);
  line.text("}\n");
  sh::write(line.str());
  return 0;
}
