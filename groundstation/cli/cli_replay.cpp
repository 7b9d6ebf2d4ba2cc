// swarm-gs replay FILE.mcap [--rate K]: a recording back on DDS with its original timing (K times
// faster), so that watch, status and any DDS tool see the recorded swarm. Commands and
// trajectories are not replayed unless asked for with --topics: a live vehicle on the domain would
// obey them.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "swarm/cli/json_output.hpp"
#include "swarm/groundstation/replay.hpp"
#include "swarm/mcap/mcap_reader.hpp"

namespace swarm::gs::cli {

namespace {

struct Options {
  std::string file;
  double rate = 1.0;
  std::vector<std::string> topics;
  bool json = false;
};

int run_replay(const Common& common, const Options& o) {
  ReplayOptions r{o.file, common.domain, o.rate, {}};
  try {
    r.topics =
        o.topics.empty()
            ? select_topics({"telemetry", "status", "command_ack", "link_stats", "sim_truth"})
            : select_topics(o.topics);
  } catch (const UnknownTopic& e) {
    return swarm::cli::refuse(o.json, 2, "unknown_topic", fmt::format("--topics: {}", e.what()),
                              {{"topic", e.topic()}});
  }
  install_stop_signals();
  try {
    const ReplayResult done = replay(r, [] { return stop_requested(); });
    if (!done.warning.empty()) spdlog::warn("{}", done.warning);
    if (done.stopped) {
      spdlog::info("replay stopped after {} messages", done.sent);
    } else {
      spdlog::info("replayed {} messages of {} in {:.1f} s", done.sent, o.file, done.wall_s);
    }
    if (o.json) {
      nlohmann::json topics = nlohmann::json::array();
      for (const RecordedTopic& t : r.topics) topics.push_back(t.topic);
      std::cout << nlohmann::json{{"file", o.file},          {"domain", common.domain},
                                  {"rate", o.rate},          {"topics", topics},
                                  {"sent", done.sent},       {"wall_s", done.wall_s},
                                  {"stopped", done.stopped}, {"truncated", !done.warning.empty()}}
                       .dump()
                << std::endl;
    }
  } catch (const mcap::McapReadError& e) {
    return swarm::cli::refuse(o.json, 2, to_string(e.kind()), e.what(), mcap_error_where(e));
  }
  return 0;
}

}  // namespace

Command add_replay(CLI::App& app, const Common& common) {
  auto o = std::make_shared<Options>();
  CLI::App* sub =
      app.add_subcommand("replay", "Publish a recording on DDS again, with its original timing");
  sub->add_option("file", o->file, "MCAP recording")->required();
  sub->add_option("--rate", o->rate, "K times faster than recorded")
      ->check(CLI::Range(0.01, 1000.0));
  sub->add_option(
         "--topics", o->topics,
         "Only these (default: telemetry,status,command_ack,link_stats,sim_truth; command and "
         "trajectory only when named)")
      ->delimiter(',');
  sub->add_flag("--json", o->json,
                "At the end, print what was replayed as one JSON object (messages sent, wall "
                "time, stopped, truncated), or the error (kind, message, file, offset)");
  return {sub, [o, &common] { return run_replay(common, *o); }};
}

}  // namespace swarm::gs::cli
