// Vehicle ids as people write them, on command lines and in scenario files.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace swarm::config {

// "all" (an empty list) or ids and ranges like "1,3-5". Throws std::invalid_argument naming the
// bad part.
std::vector<std::uint16_t> parse_ids(const std::string& text);
// The inverse for a sorted list: {1,2,3,7} -> "1-3,7".
std::string format_ids(const std::vector<std::uint16_t>& ids);

}  // namespace swarm::config
