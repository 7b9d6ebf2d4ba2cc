// Pictures of a recorded flight, as SVG files any browser shows: per vehicle the reference, the
// estimate and the simulated truth on each axis over time, and the disturbance estimate; for the
// swarm a top-down view of every vehicle's path.
#pragma once

#include <string>
#include <vector>

#include "swarm/groundstation/flight_report.hpp"

namespace swarm::gs {

// Writes into dir (which must exist) and returns the files written. Throws std::runtime_error
// naming a file that cannot be written.
std::vector<std::string> write_flight_plots(const FlightReport& report, const std::string& dir);

}  // namespace swarm::gs
