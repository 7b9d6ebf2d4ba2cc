// swarm-gs replay FILE.mcap [--rate K]: a recording back on DDS with its original timing (K times
// faster), so that watch, status and any DDS tool see the recorded swarm. Commands and
// trajectories are not replayed unless asked for with --topics: a live vehicle on the domain would
// obey them.
#include <fmt/format.h>
#include <signal.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <map>
#include <memory>
#include <thread>

#include "cli.hpp"
#include "swarm/groundstation/recorder.hpp"
#include "swarm/mcap/mcap_reader.hpp"
#include "swarm/idl/raw_type.hpp"

namespace swarm::gs::cli {

namespace {


struct ReplayOptions {
  std::string file;
  double rate = 1.0;
  std::vector<std::string> topics;
};

// The writer profile a topic's own writers use (same reliability, durability, liveliness).
const char* writer_profile(const std::string& topic) {
  if (topic == idl::kStatusTopic) return "status_writer";
  if (topic == idl::kCommandTopic || topic == idl::kCommandAckTopic) return "command_writer";
  if (topic == idl::kTrajectoryTopic) return "trajectory_writer";
  return "telemetry_writer";
}

int replay(const Common& common, const ReplayOptions& o) {
  std::vector<RecordedTopic> wanted;
  try {
    wanted = o.topics.empty() ? select_topics({"telemetry", "status", "command_ack", "link_stats", "sim_truth"})
                              : select_topics(o.topics);
  } catch (const std::invalid_argument& e) {
    spdlog::error("--topics: {}", e.what());
    return 2;
  }
  install_stop_signals();
  try {
    mcap::McapReader reader(o.file);
    idl::Participant participant(common.domain, "swarm-gs replay");
    std::map<std::uint16_t, idl::dds::DataWriter*> writer_of;  // by channel; nullptr: not replayed
    std::uint64_t first_log = 0, sent = 0;
    const auto start = clock_type::now();
    idl::RawSample raw;
    reader.read([&](const mcap::McapMessage& m) {
      if (stop_requested()) throw std::runtime_error("stopped");
      auto w = writer_of.find(m.channel_id);
      if (w == writer_of.end()) {
        const mcap::McapChannel& c = reader.channels().at(m.channel_id);
        idl::dds::DataWriter* writer = nullptr;
        for (const RecordedTopic& t : wanted) {
          if (t.topic != c.topic || c.message_encoding != "cdr") continue;
          const auto s = reader.schemas().find(c.schema_id);
          if (s == reader.schemas().end() || s->second.name != t.type_name) {
            spdlog::warn("{}: recorded with another type; not replayed", c.topic);
            break;
          }
          // In every vehicle's partition: the recording's commands and plans reach them.
          writer = participant.writer(participant.raw_topic(t.topic, t.type_name, t.max_size, t.keyed),
                                      writer_profile(t.topic), nullptr, {idl::kEveryVehicle});
        }
        w = writer_of.emplace(m.channel_id, writer).first;
      }
      if (!w->second) return;
      if (!first_log) first_log = m.log_time_ns;
      // As it was recorded: each message after the first at its log time, scaled by the rate.
      const auto due = start + std::chrono::nanoseconds(static_cast<std::int64_t>(
                                   static_cast<double>(m.log_time_ns - first_log) / o.rate));
      while (!stop_requested() && clock_type::now() < due) {
        std::this_thread::sleep_for(std::min<clock_type::duration>(due - clock_type::now(), std::chrono::milliseconds(50)));
      }
      raw.bytes = m.data;
      w->second->write(&raw);
      ++sent;
    });
    if (reader.truncated()) spdlog::warn("{}", reader.warning());
    spdlog::info("replayed {} messages of {} in {:.1f} s", sent, o.file,
                 std::chrono::duration<double>(clock_type::now() - start).count());
  } catch (const mcap::McapReadError& e) {
    spdlog::error("{}", e.what());
    return 2;
  } catch (const std::runtime_error& e) {
    if (!stop_requested()) throw;
    spdlog::info("replay stopped");
  }
  return 0;
}

}  // namespace

Command add_replay(CLI::App& app, const Common& common) {
  auto o = std::make_shared<ReplayOptions>();
  CLI::App* sub = app.add_subcommand("replay", "Publish a recording on DDS again, with its original timing");
  sub->add_option("file", o->file, "MCAP recording")->required();
  sub->add_option("--rate", o->rate, "K times faster than recorded")->check(CLI::Range(0.01, 1000.0));
  sub->add_option("--topics", o->topics,
                  "Only these (default: telemetry,status,command_ack,link_stats,sim_truth; command and "
                  "trajectory only when named)")
      ->delimiter(',');
  return {sub, [o, &common] { return replay(common, *o); }};
}

}  // namespace swarm::gs::cli
