// How experiment results are shown: the one-object JSON of `--json`, and the side-by-side table of
// `--compare` next to the thesis's Table 8.1.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "swarm/agent/experiment.hpp"

namespace swarm::agent {

nlohmann::json to_json(const ExperimentResult& r);

// One row per experiment; results must hold the MPC and PID run of each experiment.
std::string comparison_table(const std::vector<ExperimentResult>& mpc,
                             const std::vector<ExperimentResult>& pid);

}  // namespace swarm::agent
