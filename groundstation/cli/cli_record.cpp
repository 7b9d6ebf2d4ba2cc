// swarm-gs record FILE.mcap: the swarm's topics into an MCAP file until Ctrl-C, SIGTERM or the
// duration. Flush policy: the open chunk is written out at least every --flush seconds (0.5 by
// default), so a recorder killed outright loses at most that much; a clean stop writes the
// summary and indexes.
#include <fmt/format.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "cli.hpp"
#include "swarm/cli/json_output.hpp"
#include "swarm/groundstation/recorder.hpp"

namespace swarm::gs::cli {

namespace {

struct RecordOptions {
  std::string file;
  double duration_s = 0;
  std::vector<std::string> topics;
  double flush_s = 0.5;
  bool force = false;
  // Written (empty) once the file holds a status of each of ready_vehicles: a launch starts its
  // mission only then, so that the recording has the swarm from before its first command.
  std::string ready_file;
  std::vector<int> ready_vehicles;
  bool json = false;
};

std::string summary(const std::map<std::string, TopicCounts>& counts) {
  std::string out;
  for (const auto& [topic, c] : counts) {
    out += fmt::format("  {:<20} {:>9} messages{}{}\n", topic, c.messages,
                       c.lost ? fmt::format(", {} lost", c.lost) : "",
                       c.rejected ? fmt::format(", {} rejected", c.rejected) : "");
  }
  return out;
}

nlohmann::json counts_json(const std::map<std::string, TopicCounts>& counts) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& [topic, c] : counts) {
    out.push_back(
        {{"topic", topic}, {"messages", c.messages}, {"lost", c.lost}, {"rejected", c.rejected}});
  }
  return out;
}

int record(const Common& common, const RecordOptions& o) {
  std::vector<RecordedTopic> topics;
  try {
    topics = o.topics.empty() ? swarm_topics() : select_topics(o.topics);
  } catch (const UnknownTopic& e) {
    return swarm::cli::refuse(o.json, 2, "unknown_topic", fmt::format("--topics: {}", e.what()),
                              {{"topic", e.topic()}});
  }
  std::error_code ec;
  if (std::filesystem::exists(o.file, ec) && !o.force) {
    return swarm::cli::refuse(o.json, 2, "output_exists",
                              fmt::format("{}: exists; give --force to replace it", o.file),
                              {{"file", o.file}});
  }
  std::unique_ptr<mcap::McapWriter> file;
  try {
    file = std::make_unique<mcap::McapWriter>(o.file);
  } catch (const mcap::McapError& e) {
    return swarm::cli::refuse(o.json, 1, "cannot_write", e.what(), {{"file", o.file}});
  }
  install_stop_signals();
  idl::Participant participant(common.domain, "swarm-gs record");
  try {
    Recorder recorder(participant, *file, topics);
    spdlog::info("recording {} topics on domain {} into {}", topics.size(), common.domain, o.file);
    const auto start = clock_type::now();
    auto next_flush = start, next_report = start + std::chrono::seconds(1);
    const auto flush_every =
        std::chrono::duration_cast<clock_type::duration>(std::chrono::duration<double>(o.flush_s));
    bool ready = o.ready_file.empty();
    while (!stop_requested()) {
      const auto now = clock_type::now();
      if (o.duration_s > 0 && now - start >= std::chrono::duration<double>(o.duration_s)) break;
      recorder.poll();
      if (!ready) {
        ready = true;
        for (int id : o.ready_vehicles)
          ready = ready && recorder.vehicles_recorded().count(static_cast<std::uint16_t>(id));
        if (ready && !std::ofstream(o.ready_file)) {
          return swarm::cli::refuse(o.json, 1, "cannot_write",
                                    fmt::format("{}: cannot write the ready file", o.ready_file),
                                    {{"file", o.ready_file}});
        }
      }
      if (now >= next_flush) {
        file->flush();
        next_flush = now + flush_every;
      }
      if (now >= next_report) {
        std::uint64_t lost = 0;
        for (const auto& [t, c] : recorder.counts()) lost += c.lost + c.rejected;
        spdlog::info("{} messages, {:.2f} MB, {} lost", file->message_count(),
                     static_cast<double>(file->bytes_written()) / 1e6, lost);
        next_report = now + std::chrono::seconds(1);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    recorder.poll();
    const auto counts = recorder.counts();
    file->close();
    if (o.json) {
      std::cout << nlohmann::json{{"file", o.file},
                                  {"domain", common.domain},
                                  {"messages", file->message_count()},
                                  {"bytes", file->bytes_written()},
                                  {"topics", counts_json(counts)}}
                       .dump()
                << std::endl;
    } else {
      std::cout << fmt::format("{}: {} messages\n", o.file, file->message_count())
                << summary(counts) << std::flush;
    }
  } catch (const mcap::McapError& e) {
    // The writer has left what it had written a readable file.
    return swarm::cli::refuse(o.json, 1, "write_failed",
                              fmt::format("{}; what was recorded before stays readable", e.what()),
                              {{"file", o.file}});
  }
  return 0;
}

}  // namespace

Command add_record(CLI::App& app, const Common& common) {
  auto o = std::make_shared<RecordOptions>();
  CLI::App* sub = app.add_subcommand(
      "record", "Record the swarm's topics into an MCAP file (Foxglove, PlotJuggler)");
  sub->add_option("file", o->file, "MCAP file to write")->required();
  sub->add_option("--duration", o->duration_s, "Stop after this long [s] (0: on Ctrl-C or SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option(
         "--topics", o->topics,
         "Only these topics (telemetry,status,command,command_ack,trajectory,link_stats,sim_truth)")
      ->delimiter(',');
  sub->add_option("--flush", o->flush_s,
                  "Write out the open chunk at least this often [s]: a crash loses at most that")
      ->check(CLI::Range(0.05, 10.0));
  sub->add_flag("--force", o->force, "Replace the file if it exists");
  sub->add_option("--ready-file", o->ready_file,
                  "Create this file once a status of each --ready-vehicles is recorded (what "
                  "swarm-gs launch waits for)");
  sub->add_option("--ready-vehicles", o->ready_vehicles, "Vehicle ids for --ready-file")
      ->delimiter(',')
      ->check(CLI::Range(1, 65535));
  sub->add_flag("--json", o->json,
                "At the end, print what was recorded as one JSON object (messages, bytes, per "
                "topic messages, lost, rejected), or the error (kind, message, file or topic)");
  return {sub, [o, &common] { return record(common, *o); }};
}

}  // namespace swarm::gs::cli
