#include "swarm/bridge/radio_air.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>

namespace swarm::bridge {
namespace {

// 8N1: a start and a stop bit around every byte.
constexpr double kUartBitsPerByte = 10.0;
constexpr double kNsPerS = 1e9;
constexpr double kNsPerMs = 1e6;
// ZigBee reserves the 16-bit addresses 0xFFF8-0xFFFF (broadcast groups, FFFE "unknown").
constexpr std::uint16_t kFirstReserved16 = 0xFFF8;

std::int64_t ms_to_ns(double ms) { return static_cast<std::int64_t>(std::llround(ms * kNsPerMs)); }

bool in_unit_interval(double p) { return p >= 0.0 && p <= 1.0; }
bool non_negative(double v) { return v >= 0.0 && std::isfinite(v); }  // false for NaN too

void require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("radio air: ") + what);
}

std::vector<std::uint8_t> frame_data_of(std::size_t length, const std::uint8_t* buffer) {
  return std::vector<std::uint8_t>(buffer, buffer + length);
}

// What a frame takes on a serial line in that mode; AP=2 escapes make it mode- and
// content-dependent.
std::size_t wire_bytes(fw::XbeeApiMode mode, const std::uint8_t* frame_data, std::size_t length) {
  std::uint8_t wire[fw::kXbeeMaxEncodedFrame];
  return fw::xbee_encode(mode, frame_data, length, wire, sizeof wire);
}

}  // namespace

RadioAir::RadioAir(const AirConfig& config) : config_(config), rng_(config.seed) {
  require(config.bandwidth_bps > 0.0 && std::isfinite(config.bandwidth_bps),
          "bandwidth_bps must be positive");
  require(non_negative(config.latency_ms), "latency_ms must be >= 0");
  require(non_negative(config.jitter_ms), "jitter_ms must be >= 0");
  require(in_unit_interval(config.loss), "loss must be within 0..1");
  require(in_unit_interval(config.route_discovery), "route_discovery must be within 0..1");
  require(non_negative(config.route_discovery_min_ms) &&
              non_negative(config.route_discovery_max_ms) &&
              config.route_discovery_min_ms <= config.route_discovery_max_ms,
          "route discovery range must be 0 <= min <= max");
  require(non_negative(config.mac_ack_wait_ms) && non_negative(config.mac_backoff_max_ms),
          "MAC timings must be >= 0");
  require(non_negative(config.address_discovery_timeout_ms),
          "address_discovery_timeout_ms must be >= 0");
  // The Transmit Status carries the retry count in one byte.
  require(config.mac_retries <= 255, "mac_retries must be <= 255");
  // Beyond these a Transmit Request carrying the payload would not fit the codec's frames.
  require(config.max_rf_payload >= 1 && config.max_rf_payload <= fw::kXbeeMaxTransmitRfData,
          "max_rf_payload out of range");
  require(config.max_broadcast_rf_payload >= 1 &&
              config.max_broadcast_rf_payload <= fw::kXbeeMaxTransmitRfData,
          "max_broadcast_rf_payload out of range");
  require(config.max_rf_payload <= 0xFFFF, "max_rf_payload must fit NP");
  require(config.tx_buffer_frames >= 1, "tx_buffer_frames must be >= 1");
  require(non_negative(config.uart_bps), "uart_bps must be >= 0");
}

std::size_t RadioAir::add_module(std::uint64_t address64, bool is_coordinator,
                                 const std::string& node_identifier, fw::XbeeApiMode api_mode) {
  // 0 addresses the coordinator and FFFF broadcasts, so no module can own either.
  require(address64 != kCoordinator64 && address64 != fw::kXbeeBroadcast64,
          "address64 0 and 000000000000FFFF are reserved");
  require(api_mode == fw::XbeeApiMode::kUnescaped || api_mode == fw::XbeeApiMode::kEscaped,
          "api_mode must be 1 or 2");
  require(node_identifier.size() <= kMaxNodeIdentifierChars, "node identifier above 20 chars");
  for (const Module& m : modules_) {
    require(m.address64 != address64, "duplicate address64");
    require(!(is_coordinator && m.is_coordinator), "a network has one coordinator");
  }

  Module m;
  m.address64 = address64;
  m.is_coordinator = is_coordinator;
  m.node_identifier = node_identifier;
  m.api_mode = api_mode;
  m.decoder = fw::XbeeDecoder(api_mode);
  if (is_coordinator) {
    m.address16 = 0x0000;
  } else {
    // A real network hands out random 16-bit addresses; a fold of the 64-bit one is as arbitrary
    // but stays the same whatever order the modules are added in or what the RNG has drawn.
    auto fold = static_cast<std::uint16_t>(
        (address64 ^ (address64 >> 16) ^ (address64 >> 32) ^ (address64 >> 48)) & 0xFFFFu);
    auto taken = [&](std::uint16_t a) {
      if (a == 0x0000 || a >= kFirstReserved16) return true;
      return std::any_of(modules_.begin(), modules_.end(),
                         [a](const Module& o) { return o.address16 == a; });
    };
    while (taken(fold)) fold = static_cast<std::uint16_t>(fold + 1u);
    m.address16 = fold;
  }
  modules_.push_back(std::move(m));
  return modules_.size() - 1;
}

// ---- Driver interface --------------------------------------------------------------------------

void RadioAir::advance(std::int64_t now_ns) {
  if (!started_) {
    started_ = true;
    first_ns_ = now_ns;
    now_ns_ = now_ns;
  }
  now_ns = std::max(now_ns, now_ns_);
  run_until(now_ns);
  now_ns_ = now_ns;
}

void RadioAir::feed(std::size_t module, const std::uint8_t* bytes, std::size_t count,
                    std::int64_t now_ns) {
  Module& m = modules_.at(module);
  advance(now_ns);
  const double byte_ns = config_.uart_bps > 0.0 ? kUartBitsPerByte * kNsPerS / config_.uart_bps : 0;
  // The bytes queue in the serial line (the pty) behind whatever is still crossing it.
  const std::int64_t start_ns = std::max(now_ns_, m.uart_in_free_ns);
  for (std::size_t i = 0; i < count; ++i) {
    if (m.decoder.push(bytes[i]) != fw::XbeePush::kFrame) continue;
    ++m.stats.frames_in;
    const auto arrived_ns =
        start_ns + static_cast<std::int64_t>(std::llround(static_cast<double>(i + 1) * byte_ns));
    schedule(arrived_ns, EventKind::kFrameIn, module,
             frame_data_of(m.decoder.frame_length(), m.decoder.frame_data()));
  }
  m.uart_in_free_ns =
      start_ns + static_cast<std::int64_t>(std::llround(static_cast<double>(count) * byte_ns));
  refresh_decoder_stats(m);
}

std::vector<std::uint8_t> RadioAir::take_output(std::size_t module) {
  Module& m = modules_.at(module);
  std::vector<std::uint8_t> out;
  while (!m.output.empty() && m.output.front().done_ns <= now_ns_) {
    const std::vector<std::uint8_t>& wire = m.output.front().wire;
    out.insert(out.end(), wire.begin(), wire.end());
    m.output.pop_front();
  }
  return out;
}

std::int64_t RadioAir::next_event_ns() const {
  std::int64_t next = events_.empty() ? kNever : events_.begin()->first.first;
  next = std::min(next, next_channel_start().first);
  for (const Module& m : modules_) {
    if (!m.output.empty()) next = std::min(next, m.output.front().done_ns);
  }
  return next;
}

double RadioAir::channel_utilisation() const {
  const std::int64_t elapsed_ns = now_ns_ - first_ns_;
  if (elapsed_ns <= 0) return 0.0;
  return static_cast<double>(air_stats_.busy_ns) / static_cast<double>(elapsed_ns);
}

// ---- Event loop --------------------------------------------------------------------------------

void RadioAir::run_until(std::int64_t until_ns) {
  for (;;) {
    const std::int64_t event_ns = events_.empty() ? kNever : events_.begin()->first.first;
    const auto [channel_ns, sender] = next_channel_start();
    const std::int64_t t_ns = std::min(event_ns, channel_ns);
    if (t_ns == kNever || t_ns > until_ns) return;
    // Events first on a tie: a frame that arrives just as the channel frees competes for it, and an
    // attempt that ends frees the channel before the next one is chosen.
    if (event_ns <= channel_ns) {
      auto node = events_.extract(events_.begin());
      handle(event_ns, node.mapped());
    } else {
      start_attempt(channel_ns, sender);
    }
  }
}

std::pair<std::int64_t, std::size_t> RadioAir::next_channel_start() const {
  std::int64_t best_ready_ns = kNever;
  std::uint64_t best_order = 0;
  std::size_t best = 0;
  for (std::size_t i = 0; i < modules_.size(); ++i) {
    const std::deque<TxJob>& tx = modules_[i].tx;
    if (tx.empty() || tx.front().on_air) continue;
    const TxJob& job = tx.front();
    if (job.ready_ns < best_ready_ns || (job.ready_ns == best_ready_ns && job.order < best_order)) {
      best_ready_ns = job.ready_ns;
      best_order = job.order;
      best = i;
    }
  }
  if (best_ready_ns == kNever) return {kNever, 0};
  return {std::max(best_ready_ns, channel_free_ns_), best};
}

void RadioAir::schedule(std::int64_t at_ns, EventKind kind, std::size_t module,
                        std::vector<std::uint8_t> frame_data) {
  events_.emplace(EventKey{at_ns, next_order_++}, Event{kind, module, std::move(frame_data)});
}

void RadioAir::handle(std::int64_t now_ns, Event& event) {
  switch (event.kind) {
    case EventKind::kFrameIn:
      handle_frame_in(now_ns, event.module, event.frame_data);
      break;
    case EventKind::kAirEnd:
      end_attempt(now_ns, event.module);
      break;
    case EventKind::kEmit:
      emit_now(now_ns, event.module, event.frame_data);
      break;
  }
}

void RadioAir::handle_frame_in(std::int64_t now_ns, std::size_t module,
                               const std::vector<std::uint8_t>& frame_data) {
  Module& m = modules_[module];
  const auto type = static_cast<fw::XbeeFrameType>(frame_data.front());
  if (type == fw::XbeeFrameType::kTransmitRequest) {
    fw::XbeeTransmitRequest request;
    if (fw::xbee_parse(frame_data.data(), frame_data.size(), request) == fw::XbeeParseError::kOk) {
      handle_transmit_request(now_ns, module, request,
                              wire_bytes(m.api_mode, frame_data.data(), frame_data.size()));
      return;
    }
  } else if (type == fw::XbeeFrameType::kAtCommand) {
    fw::XbeeAtCommand command;
    if (fw::xbee_parse(frame_data.data(), frame_data.size(), command) == fw::XbeeParseError::kOk) {
      handle_at_command(now_ns, module, command);
      return;
    }
  } else {
    ++m.stats.frames_unsupported;
    return;
  }
  ++m.malformed;
  refresh_decoder_stats(m);
}

void RadioAir::handle_transmit_request(std::int64_t now_ns, std::size_t module,
                                       const fw::XbeeTransmitRequest& request,
                                       std::size_t request_wire_bytes) {
  Module& m = modules_[module];
  ++m.stats.transmit_requests;
  const bool broadcast = request.destination64 == fw::kXbeeBroadcast64;
  const std::size_t limit = broadcast ? config_.max_broadcast_rf_payload : config_.max_rf_payload;
  if (request.rf_length > limit) {
    ++m.stats.oversize;
    ++m.stats.deliveries_failed;
    send_status(now_ns, module, request.frame_id, request.destination16, 0,
                kDeliveryPayloadTooLarge, kDiscoveryNone);
    return;
  }
  if (m.tx.size() >= config_.tx_buffer_frames) {
    ++m.stats.buffer_overflows;
    ++m.stats.deliveries_failed;
    send_status(now_ns, module, request.frame_id, request.destination16, 0, kDeliveryResourceError,
                kDiscoveryNone);
    return;
  }

  TxJob job;
  job.frame_id = request.frame_id;
  job.destination16 = request.destination16;
  job.rf_data.assign(request.rf_data, request.rf_data + request.rf_length);
  job.request_wire_bytes = request_wire_bytes;
  job.accepted_ns = now_ns;
  if (broadcast) {
    job.kind = TxKind::kBroadcast;
  } else {
    job.kind = TxKind::kUnknown;
    for (std::size_t i = 0; i < modules_.size(); ++i) {
      if (i == module) continue;  // a module does not reach itself over the air
      const bool match = request.destination64 == kCoordinator64
                             ? modules_[i].is_coordinator
                             : modules_[i].address64 == request.destination64;
      if (match) {
        job.kind = TxKind::kUnicast;
        job.target = i;
        break;
      }
    }
  }
  const bool retries =
      job.kind == TxKind::kUnicast && (request.options & kTransmitOptionDisableRetries) == 0;
  job.max_attempts = 1 + (retries ? config_.mac_retries : 0u);
  m.tx.push_back(std::move(job));
  m.stats.max_queue_depth = std::max(m.stats.max_queue_depth, m.tx.size());
  if (m.tx.size() == 1) prepare_head(now_ns, module);
}

void RadioAir::handle_at_command(std::int64_t now_ns, std::size_t module,
                                 const fw::XbeeAtCommand& command) {
  Module& m = modules_[module];
  fw::XbeeAtCommandResponse response;
  response.frame_id = command.frame_id;
  response.command[0] = command.command[0];
  response.command[1] = command.command[1];
  response.status = kAtOk;
  auto put = [&response](std::uint64_t value, std::size_t bytes) {
    for (std::size_t i = 0; i < bytes; ++i) {
      response.data[i] = static_cast<std::uint8_t>((value >> (8 * (bytes - 1 - i))) & 0xFFu);
    }
    response.data_length = bytes;
  };
  // Modules take AT commands in either case.
  const std::string name = {
      static_cast<char>(std::toupper(static_cast<unsigned char>(command.command[0]))),
      static_cast<char>(std::toupper(static_cast<unsigned char>(command.command[1])))};
  const bool query = command.parameter_length == 0;
  fw::XbeeApiMode new_mode = m.api_mode;

  if (name == "NP" || name == "SH" || name == "SL" || name == "MY" || name == "AI") {
    // Read-only registers in the simulator.
    if (!query) {
      response.status = kAtInvalidParameter;
    } else if (name == "NP") {
      put(config_.max_rf_payload, 2);
    } else if (name == "SH") {
      put(m.address64 >> 32, 4);
    } else if (name == "SL") {
      put(m.address64 & 0xFFFFFFFFu, 4);
    } else if (name == "MY") {
      put(m.address16, 2);
    } else {
      put(0x00, 1);  // AI 0: joined, the simulated network is always formed
    }
  } else if (name == "AP") {
    if (query) {
      put(static_cast<std::uint8_t>(m.api_mode), 1);
    } else if (command.parameter_length == 1 &&
               (command.parameter[0] == 1 || command.parameter[0] == 2)) {
      new_mode = static_cast<fw::XbeeApiMode>(command.parameter[0]);
    } else {
      response.status = kAtInvalidParameter;  // AP=0 (transparent) is not emulated
    }
  } else if (name == "NI") {
    if (query) {
      for (std::size_t i = 0; i < m.node_identifier.size(); ++i) {
        response.data[i] = static_cast<std::uint8_t>(m.node_identifier[i]);
      }
      response.data_length = m.node_identifier.size();
    } else if (command.parameter_length <= kMaxNodeIdentifierChars) {
      m.node_identifier.assign(command.parameter, command.parameter + command.parameter_length);
    } else {
      response.status = kAtInvalidParameter;
    }
  } else if (name == "AC" || name == "WR") {
    // Settings apply at once and nothing persists, so both are no-ops that a driver may still send.
    if (!query) response.status = kAtInvalidParameter;
  } else {
    response.status = kAtInvalidCommand;
  }

  // Frame id 0 asks for no response, exactly as for a Transmit Request.
  if (command.frame_id != 0) {
    std::uint8_t buffer[fw::kXbeeMaxFrameData];
    const std::size_t length = fw::xbee_build(response, buffer, sizeof buffer);
    emit_now(now_ns, module, frame_data_of(length, buffer));
  }
  // The response still goes out in the mode the command came in; everything after uses the new one.
  // Bytes already fed were decoded in the old mode when they arrived.
  if (new_mode != m.api_mode) {
    const fw::XbeeDecoderCounters& c = m.decoder.counters();
    m.earlier_bad +=
        std::uint64_t{c.bad_checksum} + c.oversize + c.empty + c.truncated + c.bad_escape;
    m.earlier_garbage += c.garbage_bytes;
    m.decoder = fw::XbeeDecoder(new_mode);
    m.api_mode = new_mode;
    refresh_decoder_stats(m);
  }
}

// ---- The air -----------------------------------------------------------------------------------

void RadioAir::prepare_head(std::int64_t now_ns, std::size_t module) {
  TxJob& job = modules_[module].tx.front();
  job.ready_ns = std::max(job.accepted_ns, now_ns);
  // Drawn only when enabled, so turning the feature off leaves every other draw where it was.
  if (job.kind == TxKind::kUnicast && config_.route_discovery > 0.0 &&
      chance(config_.route_discovery)) {
    job.ready_ns += uniform_ns(config_.route_discovery_min_ms, config_.route_discovery_max_ms);
    job.discovery_status = kDiscoveryRoute;
  }
  job.order = next_order_++;
}

void RadioAir::finish_head(std::int64_t now_ns, std::size_t module) {
  Module& m = modules_[module];
  m.tx.pop_front();
  if (!m.tx.empty()) prepare_head(now_ns, module);
}

void RadioAir::start_attempt(std::int64_t now_ns, std::size_t module) {
  Module& m = modules_[module];
  TxJob& job = m.tx.front();
  job.on_air = true;
  ++job.attempts;
  // An address discovery carries the address it looks for, not the payload.
  const std::size_t rf_bytes = job.kind == TxKind::kUnknown ? 0 : job.rf_data.size();
  job.airtime_ns = airtime_ns(rf_bytes);
  channel_free_ns_ = now_ns + job.airtime_ns;
  ++m.stats.transmissions;
  m.stats.bytes_on_air += rf_bytes + config_.overhead_bytes;
  ++air_stats_.transmissions;
  if (job.kind == TxKind::kUnicast) job.last_attempt_lost = chance(config_.loss);
  schedule(channel_free_ns_, EventKind::kAirEnd, module);
}

void RadioAir::end_attempt(std::int64_t now_ns, std::size_t module) {
  Module& m = modules_[module];
  TxJob& job = m.tx.front();
  job.on_air = false;
  air_stats_.busy_ns += job.airtime_ns;
  const unsigned retries_used = job.attempts - 1;

  switch (job.kind) {
    case TxKind::kUnicast: {
      if (!job.last_attempt_lost) {
        const std::int64_t at_ns = deliver(now_ns, job.target, module, kReceiveAcknowledged, job);
        ++m.stats.deliveries_ok;
        send_status(at_ns, module, job.frame_id, modules_[job.target].address16, retries_used,
                    kDeliverySuccess, job.discovery_status);
        finish_head(now_ns, module);
      } else if (job.attempts < job.max_attempts) {
        ++m.stats.retries;
        job.ready_ns = now_ns + ms_to_ns(config_.mac_ack_wait_ms) +
                       uniform_ns(0.0, config_.mac_backoff_max_ms);
        job.order = next_order_++;
      } else {
        const std::int64_t gave_up_ns = now_ns + ms_to_ns(config_.mac_ack_wait_ms);
        ++m.stats.deliveries_failed;
        const std::size_t would_be_bytes = receive_wire_bytes(job, module, job.target);
        send_status(gave_up_ns + post_air_delay_ns(job, would_be_bytes), module, job.frame_id,
                    job.destination16, retries_used, kDeliveryNetworkAckFailure,
                    job.discovery_status);
        finish_head(gave_up_ns, module);
      }
      break;
    }
    case TxKind::kBroadcast: {
      for (std::size_t r = 0; r < modules_.size(); ++r) {
        if (r == module) continue;
        if (chance(config_.loss)) {
          ++modules_[r].stats.broadcasts_missed;
          continue;
        }
        deliver(now_ns, r, module, kReceiveBroadcast, job);
      }
      ++m.stats.deliveries_ok;
      // Timed as if the sender had been a receiver too.
      const std::size_t own_bytes = receive_wire_bytes(job, module, module);
      send_status(now_ns + post_air_delay_ns(job, own_bytes), module, job.frame_id,
                  fw::kXbeeUnknown16, 0, kDeliverySuccess, kDiscoveryNone);
      finish_head(now_ns, module);
      break;
    }
    case TxKind::kUnknown: {
      // The module waits for an answer that never comes, but keeps sending the rest of its buffer
      // meanwhile: the discovery request itself is already off the air.
      ++m.stats.deliveries_failed;
      send_status(now_ns + ms_to_ns(config_.address_discovery_timeout_ms), module, job.frame_id,
                  job.destination16, 0, kDeliveryAddressNotFound, kDiscoveryAddress);
      finish_head(now_ns, module);
      break;
    }
  }
}

std::int64_t RadioAir::post_air_delay_ns(const TxJob& job, std::size_t receive_wire_bytes) {
  const std::int64_t accounted_ns = uart_ns(job.request_wire_bytes) +
                                    airtime_ns(job.rf_data.size()) + uart_ns(receive_wire_bytes);
  const std::int64_t base_ns =
      std::max<std::int64_t>(0, ms_to_ns(config_.latency_ms) - accounted_ns);
  const std::int64_t jitter_ns = uniform_ns(-config_.jitter_ms, config_.jitter_ms);
  return std::max<std::int64_t>(0, base_ns + jitter_ns);
}

// ---- Serial output -----------------------------------------------------------------------------

void RadioAir::send_status(std::int64_t at_ns, std::size_t module, std::uint8_t frame_id,
                           std::uint16_t destination16, unsigned retries, std::uint8_t delivery,
                           std::uint8_t discovery) {
  if (frame_id == 0) return;
  fw::XbeeTransmitStatus status;
  status.frame_id = frame_id;
  status.destination16 = destination16;
  status.retry_count = static_cast<std::uint8_t>(std::min(retries, 255u));
  status.delivery_status = delivery;
  status.discovery_status = discovery;
  std::uint8_t buffer[fw::kXbeeMaxFrameData];
  const std::size_t length = fw::xbee_build(status, buffer, sizeof buffer);
  schedule(at_ns, EventKind::kEmit, module, frame_data_of(length, buffer));
}

std::vector<std::uint8_t> RadioAir::receive_packet_frame(
    std::size_t sender, std::uint8_t options, const std::vector<std::uint8_t>& rf_data) const {
  fw::XbeeReceivePacket packet;
  packet.source64 = modules_[sender].address64;
  packet.source16 = modules_[sender].address16;
  packet.options = options;
  std::copy(rf_data.begin(), rf_data.end(), packet.rf_data);
  packet.rf_length = rf_data.size();
  std::uint8_t buffer[fw::kXbeeMaxFrameData];
  const std::size_t length = fw::xbee_build(packet, buffer, sizeof buffer);
  return frame_data_of(length, buffer);
}

std::size_t RadioAir::receive_wire_bytes(const TxJob& job, std::size_t sender,
                                         std::size_t receiver) const {
  const std::vector<std::uint8_t> frame =
      receive_packet_frame(sender, kReceiveAcknowledged, job.rf_data);
  return wire_bytes(modules_[receiver].api_mode, frame.data(), frame.size());
}

std::int64_t RadioAir::deliver(std::int64_t now_ns, std::size_t receiver, std::size_t sender,
                               std::uint8_t options, const TxJob& job) {
  std::vector<std::uint8_t> frame = receive_packet_frame(sender, options, job.rf_data);
  const std::size_t bytes = wire_bytes(modules_[receiver].api_mode, frame.data(), frame.size());
  const std::int64_t at_ns = now_ns + post_air_delay_ns(job, bytes);
  schedule(at_ns, EventKind::kEmit, receiver, std::move(frame));
  return at_ns;
}

void RadioAir::emit_now(std::int64_t now_ns, std::size_t module,
                        const std::vector<std::uint8_t>& frame_data) {
  Module& m = modules_[module];
  if (!frame_data.empty() &&
      frame_data.front() == static_cast<std::uint8_t>(fw::XbeeFrameType::kReceivePacket)) {
    ++m.stats.packets_received;
  }
  std::uint8_t wire[fw::kXbeeMaxEncodedFrame];
  const std::size_t length =
      fw::xbee_encode(m.api_mode, frame_data.data(), frame_data.size(), wire, sizeof wire);
  PendingOutput out;
  out.done_ns = std::max(now_ns, m.uart_out_free_ns) + uart_ns(length);
  out.wire.assign(wire, wire + length);
  m.uart_out_free_ns = out.done_ns;
  m.output.push_back(std::move(out));
}

void RadioAir::refresh_decoder_stats(Module& m) {
  const fw::XbeeDecoderCounters& c = m.decoder.counters();
  m.stats.frames_bad = m.earlier_bad + c.bad_checksum + c.oversize + c.empty + c.truncated +
                       c.bad_escape + m.malformed;
  m.stats.garbage_bytes = m.earlier_garbage + c.garbage_bytes;
}

// ---- Units and randomness ----------------------------------------------------------------------

std::int64_t RadioAir::uart_ns(std::size_t bytes) const {
  if (config_.uart_bps <= 0.0) return 0;
  return static_cast<std::int64_t>(
      std::llround(static_cast<double>(bytes) * kUartBitsPerByte * kNsPerS / config_.uart_bps));
}

std::int64_t RadioAir::airtime_ns(std::size_t rf_bytes) const {
  const double bits = static_cast<double>(rf_bytes + config_.overhead_bytes) * 8.0;
  return static_cast<std::int64_t>(std::llround(bits * kNsPerS / config_.bandwidth_bps));
}

// From the raw 64-bit draws rather than std::uniform_real_distribution, whose algorithm the
// standard leaves open, so a seed gives the same run with any standard library.
double RadioAir::uniform01() { return static_cast<double>(rng_() >> 11) * 0x1.0p-53; }

bool RadioAir::chance(double probability) { return uniform01() < probability; }

std::int64_t RadioAir::uniform_ns(double min_ms, double max_ms) {
  return ms_to_ns(min_ms + (max_ms - min_ms) * uniform01());
}

}  // namespace swarm::bridge
