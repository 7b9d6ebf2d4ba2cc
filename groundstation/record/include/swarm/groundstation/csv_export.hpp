// Recorded swarm messages as CSV rows: for each type the ground station knows (by its schema name),
// a header with units and the rows of one message (one, or one per point of a trajectory), decoded
// from its CDR bytes with the generated types. Used by `swarm-gs export`.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace swarm::gs {

struct CsvFormat {
  std::vector<std::string> header;  // after the leading "log_time_ns" column
  // Decodes one message: its vehicle id and the rows' values; false if the bytes do not decode.
  std::function<bool(const std::uint8_t* data, std::size_t size, std::uint16_t& vehicle_id,
                     std::vector<std::vector<std::string>>& rows)>
      rows;
};

// None for a schema this ground station does not know.
std::optional<CsvFormat> csv_format(const std::string& schema_name);

}  // namespace swarm::gs
