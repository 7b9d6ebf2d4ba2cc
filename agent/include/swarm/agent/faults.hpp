// Faults injected into a simulated vehicle (swarm-agent run --inject), to prove that it protects
// itself: a sensor whose samples stop (for good, or for a while) and a gust that pushes it. Given on
// the command line as KIND@START[+DURATION][:X,Y,Z], times in seconds of the vehicle's simulated
// time:
//   flow@12         the optical flow stops at 12 s, for good
//   sonar@12+3      the sonar is silent from 12 s to 15 s
//   gust@20+1.5:1,0,0  a push of (1, 0, 0) m/s^2 from 20 s to 21.5 s
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "swarm/agent/plant.hpp"
#include "swarm/agent/sensors.hpp"

namespace swarm::agent {

struct InjectedFault {
  enum class Kind { kFlow, kSonar, kGust } kind = Kind::kFlow;
  double start_s = 0;
  double duration_s = std::numeric_limits<double>::infinity();
  Vec3 push_m_s2{0, 0, 0};  // gust only
};

// Throws std::invalid_argument naming what is wrong with `text`.
InjectedFault parse_fault(const std::string& text);

class FaultSchedule {
 public:
  FaultSchedule() = default;
  explicit FaultSchedule(std::vector<InjectedFault> faults) : faults_(std::move(faults)) {}
  bool empty() const { return faults_.empty(); }
  // The sensor faults in effect at t, and the environment with the gusts in effect added.
  SensorFaults sensors_at(double t_s) const;
  Environment environment_at(double t_s, Environment env) const;

 private:
  std::vector<InjectedFault> faults_;
};

}  // namespace swarm::agent
