// The flight core never allocates: malloc and operator new are replaced for this binary and count
// every call made while counting is switched on, around building the tables, initialising a core
// and every control step of a closed-loop flight.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "swarm/agent/experiment.hpp"
#include "swarm/agent/plant.hpp"
#include "swarm/agent/sensors.hpp"
#include "swarm/agent/trajectory.hpp"

extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);
extern "C" void* __libc_memalign(std::size_t, std::size_t);
extern "C" void __libc_free(void*);

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
void note() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
}

struct Counting {
  Counting() {
    g_allocations = 0;
    g_counting = true;
  }
  ~Counting() { g_counting = false; }
  long count() const { return g_allocations.load(); }
};
}  // namespace

extern "C" void* malloc(std::size_t n) {
  note();
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t n, std::size_t m) {
  note();
  return __libc_calloc(n, m);
}
extern "C" void* realloc(void* p, std::size_t n) {
  note();
  return __libc_realloc(p, n);
}
extern "C" int posix_memalign(void** out, std::size_t align, std::size_t n) {
  note();
  *out = __libc_memalign(align, n);
  return *out ? 0 : 12;
}
extern "C" void* aligned_alloc(std::size_t align, std::size_t n) {
  note();
  return __libc_memalign(align, n);
}
void* operator new(std::size_t n) {
  note();
  if (void* p = __libc_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }

using namespace swarm;

TEST(NoHeap, CounterSeesAllocations) {
  // The test below means something only if an allocation would be seen.
  Counting c;
  std::vector<int> v(100);
  v[3] = 1;
  EXPECT_GE(c.count(), 1);
}

TEST(NoHeap, FullControlStepAllocatesNothing) {
  const agent::ExperimentSpec spec =
      agent::load_experiment(std::string(SWARM_SOURCE_DIR) + "/configs/experiments/circle.yaml");
  for (const fw::ControllerKind controller : {fw::ControllerKind::kMpc, fw::ControllerKind::kPid}) {
    agent::VehicleConfig vehicle = spec.vehicle;
    vehicle.core.controller = controller;
    const agent::Trajectory trajectory(spec.trajectory);
    const agent::Vec3 start = trajectory.start();
    const fw::Real p0[3] = {fw::Real(start[0]), fw::Real(start[1]), fw::Real(start[2])};
    agent::Plant plant(vehicle.plant, agent::Plant::hovering(vehicle.plant, start));
    agent::Sensors sensors(vehicle.sensors, 7);
    agent::ReferenceSampler reference(trajectory, vehicle.core.period_s);

    auto tables = std::make_unique<fw::CoreTables>();
    auto core = std::make_unique<fw::FlightCore>();
    long during_setup = 0;
    {
      Counting c;
      ASSERT_EQ(tables->build(vehicle.core), fw::MpcBuildError::kNone);
      core->init(&vehicle.core, tables.get(), p0, fw::FlightMode::kTracking);
      during_setup = c.count();
    }
    EXPECT_EQ(during_setup, 0);
    long during_steps = 0;
    long qp_iterations = 0;
    const double dt = vehicle.core.period_s;
    for (int k = 0; k < 3000; ++k) {
      sensors.observe(k * dt, plant.state());
      const fw::SensorSample sample = sensors.collect(k * dt);
      const fw::CoreOutput* out = nullptr;
      {
        Counting c;
        out = &core->step(sample, reference.window());
        during_steps += c.count();
      }
      for (const auto& axis : out->axis) qp_iterations += axis.qp.iterations;
      plant.step({out->input[0], out->input[1], out->input[2], 0}, agent::Environment{}, dt);
      reference.advance();
    }
    EXPECT_EQ(during_steps, 0);
    // The steps did real work: the vehicle flew the circle (and the MPC solved its QPs).
    EXPECT_GT(std::abs(plant.state().position_m[1] - start[1]), 0.3);
    if (controller == fw::ControllerKind::kMpc) {
      EXPECT_GE(qp_iterations, 3 * 3000);
    }
  }
}
