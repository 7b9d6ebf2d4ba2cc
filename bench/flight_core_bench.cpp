// Speed targets of the flight core and the lock-step simulation:
//   one control step (filter + governor + MPC for x, y, z): median <= 2 us on the host;
//   the 92 s circle experiment simulated in <= 0.1 s wall.
// Run: build/bin/bench_flight_core --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <vector>

#include "swarm/agent/experiment.hpp"
#include "swarm/agent/sim_vehicle.hpp"
#include "swarm/agent/trajectory.hpp"

namespace {

using namespace swarm;

const char* kSource = SWARM_SOURCE_DIR;

// The core alone. A closed-loop circle flight is recorded first (the sensor samples and reference
// windows the core was given); the timed loop replays those inputs into a fresh core, which is
// deterministic and so repeats exactly the computation of the closed-loop flight.
void BM_ControlStep(benchmark::State& state) {
  const agent::ExperimentSpec spec =
      agent::load_experiment(std::string(kSource) + "/configs/experiments/circle.yaml");
  agent::VehicleConfig vehicle = spec.vehicle;
  vehicle.core.controller = state.range(0) ? fw::ControllerKind::kPid : fw::ControllerKind::kMpc;
  fw::CoreTables tables;
  agent::build_tables(vehicle, tables);
  const agent::Trajectory trajectory(spec.trajectory);
  const double dt = vehicle.core.period_s;
  const agent::Vec3 start = trajectory.start();
  const fw::Real p0[3] = {fw::Real(start[0]), fw::Real(start[1]), fw::Real(start[2])};

  constexpr int kSteps = 4000;
  std::vector<fw::SensorSample> samples;
  std::vector<fw::ReferenceWindow> windows;
  {
    agent::Plant plant(vehicle.plant, agent::Plant::hovering(vehicle.plant, start));
    agent::Sensors sensors(vehicle.sensors, 1);
    agent::ReferenceSampler reference(trajectory, dt);
    fw::FlightCore core;
    core.init(&vehicle.core, &tables, p0, fw::FlightMode::kTracking);
    for (int k = 0; k < kSteps; ++k) {
      sensors.observe(k * dt, plant.state());
      samples.push_back(sensors.collect(k * dt));
      windows.push_back(reference.window());
      const fw::CoreOutput& out = core.step(samples.back(), windows.back());
      plant.step({out.input[0], out.input[1], out.input[2], 0}, agent::Environment{}, dt);
      reference.advance();
    }
  }
  fw::FlightCore core;
  core.init(&vehicle.core, &tables, p0, fw::FlightMode::kTracking);
  int k = 0;
  for (auto _ : state) {
    if (k == kSteps) {
      state.PauseTiming();
      core.init(&vehicle.core, &tables, p0, fw::FlightMode::kTracking);
      k = 0;
      state.ResumeTiming();
    }
    benchmark::DoNotOptimize(core.step(samples[k], windows[k]));
    ++k;
  }
}
BENCHMARK(BM_ControlStep)->Arg(0)->Arg(1)->ArgName("pid")->Unit(benchmark::kMicrosecond);

void BM_CircleExperiment(benchmark::State& state) {
  const agent::ExperimentSpec spec =
      agent::load_experiment(std::string(kSource) + "/configs/experiments/circle.yaml");
  for (auto _ : state) {
    benchmark::DoNotOptimize(agent::run_experiment(spec, fw::ControllerKind::kMpc, 1));
  }
}
BENCHMARK(BM_CircleExperiment)->Unit(benchmark::kMillisecond)->Iterations(5);

}  // namespace

BENCHMARK_MAIN();
