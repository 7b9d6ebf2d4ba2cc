// swarm-gs serve: the swarm live for Foxglove (WebSocket protocol v1 on --port) and for a browser
// (the dashboard on --http-port), until Ctrl-C, SIGTERM or --duration. With --file, a recording
// instead, in time order at its original rate (or --rate times it).
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "cli.hpp"
#include "swarm/cli/json_output.hpp"
#include "swarm/groundstation/dashboard.hpp"
#include "swarm/groundstation/live_channels.hpp"
#include "swarm/groundstation/playback.hpp"
#include "swarm/stamp/stamps.hpp"

namespace swarm::gs::cli {

namespace {

struct ServeOptions {
  std::string bind = "127.0.0.1";
  int port = 8765;
  int http_port = 8080;
  std::string file;  // playback
  double rate = 1.0;
  double duration_s = 0;
  double scene_hz = 20;
  double max_queued_mb = 8;
  // Written once both ports listen: {"port", "http_port", "token", "foxglove_url",
  // "dashboard_url"}, for scripts that start the server on free ports (--port 0).
  std::string ready_file;
  bool json = false;
};

std::size_t queued_limit(const ServeOptions& o) {
  return static_cast<std::size_t>(o.max_queued_mb * 1024 * 1024);
}

nlohmann::json urls(const ServeOptions& o, const web::FoxgloveServer& fox,
                    const web::Dashboard* dash) {
  nlohmann::json j{{"port", fox.port()},
                   {"foxglove_url", fmt::format("ws://{}:{}", o.bind, fox.port())}};
  if (dash) {
    j["http_port"] = dash->port();
    j["token"] = dash->token();
    j["dashboard_url"] = fmt::format("http://{}:{}/?token={}", o.bind, dash->port(), dash->token());
  }
  return j;
}

// Logs where to connect and writes the ready file; false (logged) if it cannot be written.
bool announce(const ServeOptions& o, const nlohmann::json& where) {
  spdlog::info("Foxglove: open a Foxglove WebSocket connection to {}",
               where["foxglove_url"].get<std::string>());
  if (where.contains("dashboard_url")) {
    spdlog::info("dashboard: {} (commands need this token; without it the page is read-only)",
                 where["dashboard_url"].get<std::string>());
  }
  if (o.ready_file.empty()) return true;
  std::ofstream f(o.ready_file);
  f << where.dump() << '\n';
  if (!f) {
    spdlog::error("{}: cannot write the ready file", o.ready_file);
    return false;
  }
  return true;
}

nlohmann::json counts_json(const web::FoxgloveCounts& c) {
  return {
      {"messages", c.messages}, {"clients_dropped", c.dropped}, {"requests_refused", c.refused}};
}

bool past(const ServeOptions& o, clock_type::time_point start) {
  return o.duration_s > 0 &&
         clock_type::now() - start >= std::chrono::duration<double>(o.duration_s);
}

// The relay on a thread of its own: a sample goes to Foxglove as soon as it arrives, however long
// the scene and the dashboard's state take to build. Joined when it goes out of scope, whatever
// ends the serving.
class RelayThread {
 public:
  explicit RelayThread(web::TopicRelay& relay)
      : thread_([this, &relay] {
          try {
            while (!stop_) {
              if (relay.poll() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
            }
          } catch (const std::exception& e) {
            spdlog::error("the relay to Foxglove stopped: {}", e.what());
          }
        }) {}
  ~RelayThread() {
    stop_ = true;
    thread_.join();
  }
  RelayThread(const RelayThread&) = delete;
  RelayThread& operator=(const RelayThread&) = delete;

 private:
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

int serve_live(const Common& common, const ServeOptions& o) {
  install_stop_signals();
  web::FoxgloveServer fox(o.bind, static_cast<std::uint16_t>(o.port), "swarm-gs serve", {},
                          queued_limit(o));
  // Raw topics and the generated types cannot share a participant (raw_type.hpp).
  idl::Participant raw(common.domain, "swarm-gs serve (relay)");
  idl::Participant typed(common.domain, "swarm-gs serve");
  web::TopicRelay relay(raw, fox, swarm_topics());
  web::SceneChannels scene(fox);
  SwarmView view(typed);
  web::Dashboard dash(o.bind, static_cast<std::uint16_t>(o.http_port), typed, queued_limit(o));
  if (!announce(o, urls(o, fox, &dash))) return 1;
  spdlog::info("serving domain {}", common.domain);

  RelayThread relaying(relay);
  web::Trails trails;
  const auto start = clock_type::now();
  const auto scene_every = std::chrono::duration_cast<clock_type::duration>(
      std::chrono::duration<double>(1 / o.scene_hz));
  auto next_scene = start;
  while (!stop_requested() && !past(o, start)) {
    view.poll();
    const auto now = clock_type::now();
    if (now >= next_scene) {
      const std::uint64_t now_ns = stamp::wall_clock_ns();
      auto vehicles = web::scene_vehicles(view);
      for (const auto& v : vehicles) {
        if (v.position_m) trails.add(v.id, now_ns, *v.position_m);
      }
      scene.publish(vehicles, trails, now_ns);
      dash.publish(view, trails, now);
      next_scene = now + scene_every;
    }
    dash.poll();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (o.json) {
    std::cout << nlohmann::json{{"domain", common.domain},
                                {"foxglove", counts_json(fox.counts())},
                                {"dashboard", dash.summary()}}
                     .dump()
              << std::endl;
  }
  return 0;
}

int serve_file(const ServeOptions& o) {
  install_stop_signals();
  std::unique_ptr<web::Playback> playback;
  try {
    playback = std::make_unique<web::Playback>(o.file);
  } catch (const mcap::McapReadError& e) {
    return swarm::cli::refuse(o.json, 2, mcap::to_string(e.kind()), e.what(), mcap_error_where(e));
  }
  web::FoxgloveServer fox(o.bind, static_cast<std::uint16_t>(o.port), "swarm-gs serve " + o.file,
                          {"time"}, queued_limit(o));
  playback->advertise(fox);
  if (!announce(o, urls(o, fox, nullptr))) return 1;
  // Playback starts with the first subscription (and a moment for the client's other ones), so a
  // client connecting after the server started sees the recording from its beginning.
  spdlog::info("{}: {} messages, {:.1f} s; playing at {}x once a client subscribes", o.file,
               playback->messages(), playback->duration_s(), o.rate);
  const auto listening = clock_type::now();
  while (!fox.counts().subscriptions && !stop_requested() && !past(o, listening))
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto start = clock_type::now();
  bool playing = true;
  // After its end the server stays up (clients keep what they have) until Ctrl-C or --duration.
  while (!stop_requested() && !past(o, listening)) {
    const double elapsed = std::chrono::duration<double>(clock_type::now() - start).count();
    if (playing && !playback->play_until(fox, elapsed * o.rate)) {
      playing = false;
      spdlog::info("{}: played to its end ({} messages)", o.file, playback->played());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (o.json) {
    std::cout << nlohmann::json{{"file", o.file},
                                {"messages_played", playback->played()},
                                {"messages", playback->messages()},
                                {"foxglove", counts_json(fox.counts())}}
                     .dump()
              << std::endl;
  }
  return 0;
}

int serve(const Common& common, const ServeOptions& o) {
  try {
    return o.file.empty() ? serve_live(common, o) : serve_file(o);
  } catch (const web::WebError& e) {
    const bool bad = e.kind() == web::WebError::Kind::kBadAddress;
    return swarm::cli::refuse(o.json, bad ? 2 : 1, bad ? "bad_address" : "cannot_listen", e.what(),
                              {{"bind", o.bind}, {"port", o.port}, {"http_port", o.http_port}});
  }
}

}  // namespace

Command add_serve(CLI::App& app, const Common& common) {
  auto o = std::make_shared<ServeOptions>();
  CLI::App* sub = app.add_subcommand(
      "serve",
      "Serve the swarm live (or a recording) to Foxglove over WebSocket, and a dashboard to a "
      "browser");
  sub->add_option("--port", o->port, "Foxglove WebSocket port (0: any free one)")
      ->check(CLI::Range(0, 65535));
  sub->add_option("--http-port", o->http_port, "Dashboard port (0: any free one)")
      ->check(CLI::Range(0, 65535));
  sub->add_option("--bind", o->bind,
                  "Address to listen on (default loopback: other hosts cannot connect)");
  sub->add_option("--file", o->file,
                  "Serve this MCAP recording instead of the live swarm (no dashboard)")
      ->check(CLI::ExistingFile);
  sub->add_option("--rate", o->rate, "With --file: play at this many times the recorded rate")
      ->check(CLI::Range(0.01, 1000.0));
  sub->add_option("--duration", o->duration_s, "Stop after this long [s] (0: on Ctrl-C or SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--scene-hz", o->scene_hz,
                  "Rate of the derived scene channels and of the dashboard's updates [Hz]")
      ->check(CLI::Range(1.0, 100.0));
  sub->add_option("--max-queued-mb", o->max_queued_mb,
                  "A client with more than this unsent is dropped [MiB]")
      ->check(CLI::Range(0.1, 1024.0));
  sub->add_option("--ready-file", o->ready_file,
                  "Write the ports, the token and the URLs here (JSON) once listening");
  sub->add_flag("--json", o->json,
                "At the end, print what was served as one JSON object, or the error");
  return {sub, [o, &common] { return serve(common, *o); }};
}

}  // namespace swarm::gs::cli
