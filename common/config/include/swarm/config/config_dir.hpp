// Where the project's configuration files are found.
#pragma once

#include <string>

namespace swarm::config {

// The project's configs/ folder: $SWARM_CONFIG_DIR, else the one beside the build tree the running
// binary came from (build/bin/..), else ./configs.
std::string config_dir();

}  // namespace swarm::config
