// swarm-gs export FILE.mcap --csv DIR: one CSV per topic and vehicle (telemetry_3.csv,
// vehicle_log_3.csv, ...), a header with units, the log time first.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "swarm/cli/json_output.hpp"
#include "swarm/groundstation/csv_export.hpp"
#include "swarm/mcap/mcap_reader.hpp"

namespace swarm::gs::cli {

namespace {

struct ExportOptions {
  std::string file;
  std::string dir;
  bool force = false;
  bool json = false;
};

// "swarm/telemetry" -> "telemetry", "vehicle/3/log" -> "vehicle_log".
std::string base_name(const std::string& topic) {
  std::string t = topic.rfind("swarm/", 0) == 0 ? topic.substr(6) : topic;
  if (t.rfind("vehicle/", 0) == 0) return "vehicle_log";
  for (char& c : t) {
    if (c == '/') c = '_';
  }
  return t;
}

int run_export(const ExportOptions& o) {
  std::error_code ec;
  if (std::filesystem::exists(o.dir, ec) && !std::filesystem::is_empty(o.dir, ec) && !o.force) {
    return swarm::cli::refuse(o.json, 2, "output_exists",
                              fmt::format("{}: not empty; give --force to write into it", o.dir),
                              {{"dir", o.dir}});
  }
  std::filesystem::create_directories(o.dir, ec);
  if (ec)
    return swarm::cli::refuse(o.json, 1, "cannot_write", fmt::format("{}: {}", o.dir, ec.message()),
                              {{"dir", o.dir}});
  try {
    mcap::McapReader reader(o.file);
    std::map<std::pair<std::uint16_t, std::uint16_t>, std::unique_ptr<std::ofstream>>
        out;                                                   // (channel, vehicle)
    std::map<std::uint16_t, std::optional<CsvFormat>> format;  // by channel
    std::map<std::string, std::uint64_t> rows;
    std::map<std::string, std::pair<std::string, std::uint16_t>>
        table_of;                       // by name: topic, vehicle
    std::vector<std::string> left_out;  // topics with no CSV
    std::uint64_t undecodable = 0;
    std::vector<std::vector<std::string>> rows_of;
    reader.read(
        [&](const mcap::McapMessage& m) {
          auto f = format.find(m.channel_id);
          if (f == format.end()) {
            const mcap::McapChannel& c = reader.channels().at(m.channel_id);
            const auto s = reader.schemas().find(c.schema_id);
            auto fmt_of = s == reader.schemas().end() ? std::nullopt : csv_format(s->second.name);
            if (!fmt_of) {
              spdlog::warn("{}: no CSV for its type; left out", c.topic);
              left_out.push_back(c.topic);
            }
            f = format.emplace(m.channel_id, std::move(fmt_of)).first;
          }
          if (!f->second) return;
          std::uint16_t id = 0;
          if (!f->second->rows(m.data.data(), m.data.size(), id, rows_of)) {
            ++undecodable;
            return;
          }
          auto& file = out[{m.channel_id, id}];
          const std::string topic = reader.channels().at(m.channel_id).topic;
          if (!file) {
            const std::string path = fmt::format("{}/{}_{}.csv", o.dir, base_name(topic), id);
            file = std::make_unique<std::ofstream>(path);
            if (!*file) throw std::runtime_error(path + ": cannot be written");
            *file << "log_time_ns";
            for (const std::string& h : f->second->header) *file << ',' << h;
            *file << '\n';
          }
          for (const auto& row : rows_of) {
            *file << m.log_time_ns;
            for (const std::string& v : row) *file << ',' << v;
            *file << '\n';
          }
          const std::string name = fmt::format("{}_{}", base_name(topic), id);
          rows[name] += rows_of.size();
          table_of.emplace(name, std::make_pair(topic, id));
        },
        read_progress(o.file));
    for (auto& [key, f] : out) {
      f->flush();
      if (!*f) throw std::runtime_error(o.dir + ": writing failed (disk full?)");
    }
    if (reader.truncated()) spdlog::warn("{}", reader.warning());
    if (undecodable)
      spdlog::warn("{} messages did not decode with their type and were left out", undecodable);
    if (o.json) {
      nlohmann::json files = nlohmann::json::array();
      for (const auto& [name, n] : rows) {
        files.push_back({{"file", fmt::format("{}/{}.csv", o.dir, name)},
                         {"topic", table_of.at(name).first},
                         {"vehicle", table_of.at(name).second},
                         {"rows", n}});
      }
      nlohmann::json done = {{"file", o.file},
                             {"dir", o.dir},
                             {"messages", reader.message_count()},
                             {"files", files},
                             {"left_out_topics", left_out},
                             {"undecodable", undecodable}};
      done.update(truncation_json(reader));
      std::cout << done.dump() << std::endl;
    } else {
      for (const auto& [name, n] : rows)
        std::cout << fmt::format("{}/{}.csv: {} rows\n", o.dir, name, n);
    }
  } catch (const mcap::McapReadError& e) {
    return swarm::cli::refuse(o.json, 2, to_string(e.kind()), e.what(), mcap_error_where(e));
  } catch (const std::runtime_error& e) {
    return swarm::cli::refuse(o.json, 1, "cannot_write", e.what(), {{"dir", o.dir}});
  }
  return 0;
}

}  // namespace

Command add_export(CLI::App& app) {
  auto o = std::make_shared<ExportOptions>();
  CLI::App* sub =
      app.add_subcommand("export", "A recording as CSV: one file per topic and vehicle");
  sub->add_option("file", o->file, "MCAP recording")->required();
  sub->add_option("--csv", o->dir, "Folder for the CSV files")->required();
  sub->add_flag("--force", o->force, "Write into a folder that is not empty");
  sub->add_flag("--json", o->json,
                "Print what was written as one JSON object (files with topic, vehicle and rows; "
                "truncated) instead of the list, or the error (kind, message, file, offset)");
  return {sub, [o] { return run_export(*o); }};
}

}  // namespace swarm::gs::cli
