#include "swarm/agent/xbee_link.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <tuple>

namespace swarm::agent {

namespace {

// Plans being assembled, and plans loaded (a start may name any of them).
constexpr std::size_t kPlansKept = 4;

fw::FlightMode to_fw(msg::FlightMode m) { return static_cast<fw::FlightMode>(m); }

msg::CommandKind to_msg(fw::RadioCommandKind k) {
  switch (k) {
    case fw::RadioCommandKind::kArm: return msg::CMD_ARM;
    case fw::RadioCommandKind::kDisarm: return msg::CMD_DISARM;
    case fw::RadioCommandKind::kTakeoff: return msg::CMD_TAKEOFF;
    case fw::RadioCommandKind::kHold: return msg::CMD_HOLD;
    case fw::RadioCommandKind::kLand: return msg::CMD_LAND;
    case fw::RadioCommandKind::kEmergencyLand: return msg::CMD_EMERGENCY_LAND;
  }
  return msg::CMD_HOLD;
}

void copy_text(char* out, std::size_t capacity, const std::string& text) {
  const std::size_t n = std::min(capacity - 1, text.size());
  std::memcpy(out, text.data(), n);
  out[n] = '\0';
}

}  // namespace

XbeeLink::XbeeLink(std::string device, int baud, fw::XbeeApiMode mode, const idl::RadioEntry& radio,
                   const RadioBudget& budget, double period_s, std::uint64_t epoch_ns)
    : device_(std::move(device)),
      baud_(baud),
      mode_(mode),
      radio_(radio),
      period_s_(period_s),
      epoch_ns_(epoch_ns),
      decoder_(mode) {
  fw::MacKey key;
  std::memcpy(key.bytes, radio_.key.data(), sizeof key.bytes);
  endpoint_.init(key, radio_.vehicle_id);
  // Throws for a device that is not there at all: a typo should stop the vehicle from starting.
  port_ = std::make_unique<idl::SerialPort>(device_, baud_);
  budget_config_.budget_bps = static_cast<fw::Real>(budget.budget_bps);
  budget_config_.telemetry_max_hz = static_cast<fw::Real>(budget.telemetry_max_hz);
  budget_config_.status_interval_s = static_cast<fw::Real>(budget.status_interval_s);
  started_ = clock::now();
  link_budget_.init(&budget_config_, now_ms());
}

bool XbeeLink::open() {
  if (port_) return true;
  const auto now = clock::now();
  if (now < next_open_) return false;
  next_open_ = now + std::chrono::milliseconds(500);
  try {
    port_ = std::make_unique<idl::SerialPort>(device_, baud_);
    decoder_.reset();
    ++counters_.reconnects;
    spdlog::info("vehicle {}: radio {} is back", radio_.vehicle_id, device_);
    return true;
  } catch (const idl::SerialError&) {
    return false;
  }
}

void XbeeLink::poll() {
  if (!open()) return;
  std::uint8_t buf[512];
  try {
    for (std::size_t n; (n = port_->read(buf, sizeof buf)) > 0;) {
      for (std::size_t i = 0; i < n; ++i) {
        if (decoder_.push(buf[i]) != fw::XbeePush::kFrame) continue;
        fw::XbeeReceivePacket rx;
        if (fw::xbee_parse(decoder_.frame_data(), decoder_.frame_length(), rx) != fw::XbeeParseError::kOk) {
          continue;  // Transmit Status and AT responses: nothing to do for a vehicle
        }
        receive(rx.rf_data, rx.rf_length);
      }
    }
  } catch (const idl::SerialError& e) {
    spdlog::warn("vehicle {}: {}; reopening it", radio_.vehicle_id, e.what());
    port_.reset();
  }
}

XbeeLinkCounters XbeeLink::counters() const {
  XbeeLinkCounters k = counters_;
  const fw::XbeeDecoderCounters& c = decoder_.counters();
  k.frames_good = c.frames_good;
  k.frames_bad = c.bad_checksum + c.oversize + c.truncated + c.bad_escape + c.empty;
  const fw::RadioEndpointCounters& e = endpoint_.counters();
  k.packets_bad = e.not_for_us + e.malformed;
  k.forged = e.forged;
  k.replayed = e.replayed;
  k.duplicates = e.duplicates;
  k.telemetry_skipped = link_budget_.skipped_telemetry();
  return k;
}

void XbeeLink::receive(const std::uint8_t* rf, std::size_t length) {
  const fw::RadioEvent e = endpoint_.receive(rf, length);
  switch (e.refusal) {
    case fw::RadioRefusal::kForged:
      spdlog::warn("vehicle {}: refused a forged packet (sequence {})", radio_.vehicle_id, e.ref.sequence);
      break;
    case fw::RadioRefusal::kReplayed:
      spdlog::warn("vehicle {}: refused a replayed packet (session {}, sequence {})", radio_.vehicle_id,
                   e.ref.session, e.ref.sequence);
      break;
    default: break;
  }
  if (e.reply_length > 0) send_answer(e.reply, e.reply_length);
  if (e.kind == fw::RadioEventKind::kCommand) {
    on_command(e.ref, e.command);
  } else if (e.kind == fw::RadioEventKind::kChunk) {
    on_chunk(e.ref, e.chunk);
  }
}

void XbeeLink::on_command(const fw::RadioRef& ref, const fw::CommandBody& body) {
  msg::Command c;
  c.target_id(radio_.vehicle_id);
  c.issuer(ref.session);
  c.sequence_number(ref.sequence);
  c.kind(to_msg(body.kind));
  c.altitude_m(body.altitude_m);
  commands_.push_back(c);
}

void XbeeLink::on_chunk(const fw::RadioRef& ref, const fw::TrajectoryChunkBody& chunk) {
  fw::AckBody ack;
  if (chunk.point_count == 0) {
    // A start for a plan loaded here; any other plan must be loaded first (or sent again with its
    // start in its chunks).
    const auto loaded = loaded_.find(chunk.plan_handle);
    if (loaded == loaded_.end()) {
      ack.reason = fw::AckReason::kPlanUnknown;
      answer(ref, ack);
      return;
    }
    msg::Trajectory t;
    t.vehicle_id(radio_.vehicle_id);
    t.issuer(chunk.plan_handle);
    t.sequence_number(chunk.plan_handle);
    t.start_stamp_ns(stamp_of(chunk.start_step));
    t.points(loaded->second);
    trajectory_refs_[{chunk.plan_handle, t.start_stamp_ns()}].push_back(ref);
    trajectories_.push_back(std::move(t));
    return;
  }
  // Plans are assembled side by side: a late resend of another plan's chunk must not wipe this one.
  auto it = assembling_.find(chunk.plan_handle);
  if (it != assembling_.end() && it->second.chunk_count != chunk.chunk_count) {
    assembling_.erase(it);  // the handle came back with another plan
    it = assembling_.end();
  }
  if (it == assembling_.end()) {
    if (assembling_.size() >= kPlansKept) {
      auto oldest = assembling_.begin();
      for (auto p = assembling_.begin(); p != assembling_.end(); ++p) {
        if (p->second.touched < oldest->second.touched) oldest = p;
      }
      assembling_.erase(oldest);
    }
    it = assembling_.emplace(chunk.plan_handle, Plan{chunk.chunk_count, 0, 0, {}}).first;
  }
  Plan& plan = it->second;
  plan.touched = ++chunks_seen_;
  // Load and start at once (the bridge sends a plan this way to a vehicle that does not hold it).
  if (chunk.start_step != 0) plan.start_step = chunk.start_step;
  plan.chunks[chunk.chunk_index].assign(chunk.points, chunk.points + chunk.point_count);
  if (plan.chunks.size() < plan.chunk_count) {
    ack.accepted = true;
    ack.reason = fw::AckReason::kChunkStored;
    answer(ref, ack);
    return;
  }
  // Complete: the fleet checks and loads it, and its answer goes back on this chunk's sequence.
  std::vector<msg::TrajectoryPoint> points;
  for (const auto& [index, list] : plan.chunks) {
    for (const fw::RadioTrajectoryPoint& p : list) {
      msg::TrajectoryPoint q;
      q.t_s(p.t_s);
      msg::Vec3 v;
      v.x(p.position_m[0]);
      v.y(p.position_m[1]);
      v.z(p.position_m[2]);
      q.position_m(v);
      q.yaw_rad(p.yaw_rad);
      points.push_back(q);
    }
  }
  const std::uint16_t handle = chunk.plan_handle;
  const std::uint64_t start_ns = plan.start_step ? stamp_of(plan.start_step) : 0;
  assembling_.erase(it);
  if (!loaded_.count(handle)) {
    loaded_order_.push_back(handle);
    if (loaded_order_.size() > kPlansKept) {
      loaded_.erase(loaded_order_.front());
      loaded_order_.pop_front();
    }
  }
  loaded_[handle] = points;
  spdlog::debug("vehicle {}: plan {} complete: {} points, first ({:.2f}, {:.2f}, {:.2f})", radio_.vehicle_id, handle,
                points.size(), points.front().position_m().x(), points.front().position_m().y(),
                points.front().position_m().z());
  msg::Trajectory t;
  t.vehicle_id(radio_.vehicle_id);
  t.issuer(handle);
  t.sequence_number(handle);
  t.start_stamp_ns(start_ns);
  t.points(std::move(points));
  trajectory_refs_[{handle, start_ns}].push_back(ref);
  trajectories_.push_back(std::move(t));
}

bool XbeeLink::take_command(msg::Command& c) {
  if (commands_.empty()) return false;
  c = commands_.front();
  commands_.pop_front();
  return true;
}

bool XbeeLink::take_trajectory(msg::Trajectory& t) {
  if (trajectories_.empty()) return false;
  t = std::move(trajectories_.front());
  trajectories_.pop_front();
  return true;
}

void XbeeLink::send_ack(const msg::CommandAck& a) {
  fw::AckBody body;
  body.accepted = a.accepted();
  body.mode_after = to_fw(a.mode_after());
  body.has_answer_step = a.answer_stamp_ns() != 0;
  body.answer_step = static_cast<std::uint16_t>(step_of(a.answer_stamp_ns()) & 0xFFFFu);
  copy_text(body.text, sizeof body.text, a.reason().to_string());
  // A trajectory's answer (its issuer and sequence are its plan handle; a command's issuer is the
  // bridge's session, far above 16 bits) goes to the packet that completed or started it.
  if (a.issuer() <= 0xFFFF && a.sequence_number() == a.issuer()) {
    const auto traj = trajectory_refs_.find({static_cast<std::uint16_t>(a.issuer()), a.trajectory_start_ns()});
    if (traj == trajectory_refs_.end() || traj->second.empty()) return;  // no packet waits for it
    const bool start = a.trajectory_start_ns() != 0;
    body.reason = !a.accepted() ? fw::AckReason::kPlanRefused
                                : (start ? fw::AckReason::kPlanScheduled : fw::AckReason::kPlanLoaded);
    body.start_step = start ? step_of(a.trajectory_start_ns()) : 0;
    const RadioRef ref = traj->second.front();
    traj->second.pop_front();
    if (traj->second.empty()) trajectory_refs_.erase(traj);
    answer(ref, body);
    return;
  }
  body.reason = a.accepted() ? fw::AckReason::kOk : fw::AckReason::kRefusedByMode;
  answer({static_cast<std::uint32_t>(a.issuer()), a.sequence_number()}, body);
}

void XbeeLink::answer(const fw::RadioRef& ref, const fw::AckBody& body) {
  const std::uint8_t* bytes = nullptr;
  const std::size_t n = endpoint_.answer(ref, body, &bytes);
  if (n > 0) send_answer(bytes, n);
}

void XbeeLink::send_answer(const std::uint8_t* bytes, std::size_t n) {
  link_budget_.admit(fw::LinkTraffic::kAck, static_cast<std::uint32_t>(n), now_ms());  // always admitted
  transmit(bytes, n);
}

std::uint32_t XbeeLink::now_ms() const {
  return static_cast<std::uint32_t>(
      std::chrono::duration_cast<std::chrono::milliseconds>(clock::now() - started_).count());
}

void XbeeLink::transmit(const std::uint8_t* rf, std::size_t length) {
  if (!open()) return;
  fw::XbeeTransmitRequest tx;
  tx.frame_id = 0;  // no Transmit Status: the ack layer knows what arrived
  tx.destination64 = 0;  // the coordinator
  tx.destination16 = fw::kXbeeUnknown16;
  std::memcpy(tx.rf_data, rf, length);
  tx.rf_length = length;
  std::uint8_t wire[fw::kXbeeMaxEncodedFrame];
  const std::size_t w = fw::xbee_encode(mode_, tx, wire, sizeof wire);
  if (w == 0) return;
  try {
    port_->write(wire, w);
    counters_.bytes_sent += w;
  } catch (const idl::SerialError& e) {
    spdlog::warn("vehicle {}: {}; reopening it", radio_.vehicle_id, e.what());
    port_.reset();
  }
}

void XbeeLink::send_telemetry(const msg::Telemetry& t) {
  fw::TelemetryPacket p;
  p.vehicle_id = radio_.vehicle_id;
  p.control_step = step_of(t.sample_stamp_ns());
  p.mode = to_fw(t.mode());
  p.qp_iterations = t.qp_iterations();
  const msg::Vec3* v[4] = {&t.position_m(), &t.velocity_m_s(), &t.reference_m(), &t.disturbance_m_s2()};
  fw::Real* out[4] = {p.position_m, p.velocity_m_s, p.reference_m, p.disturbance_m_s2};
  for (int k = 0; k < 4; ++k) {
    out[k][0] = v[k]->x();
    out[k][1] = v[k]->y();
    out[k][2] = v[k]->z();
  }
  p.yaw_rad = t.yaw_rad();
  std::uint8_t buf[fw::kTelemetryBytes];
  const std::size_t n = fw::encode(p, buf, sizeof buf);
  if (n == 0 || !link_budget_.admit(fw::LinkTraffic::kTelemetry, static_cast<std::uint32_t>(n), now_ms())) {
    return;
  }
  ++counters_.telemetry_sent;
  transmit(buf, n);
}

void XbeeLink::send_status(const msg::Status& s) {
  // News goes out at once (a new mode or health, a plan begun or finished), the rest at the
  // status interval.
  const auto news = std::make_tuple(static_cast<int>(s.mode()), s.health(), s.trajectory_issuer(),
                                    s.trajectory_started_ns() != 0, s.trajectory_completed());
  fw::StatusPacket p;
  p.vehicle_id = radio_.vehicle_id;
  p.control_steps = static_cast<std::uint32_t>(s.control_steps());
  p.mode = to_fw(s.mode());
  p.health = s.health();
  p.failsafe = s.failsafe();
  p.samples_accepted = s.samples_accepted();
  p.samples_rejected = s.samples_rejected();
  p.commands_executed = s.commands_executed();
  p.commands_refused = s.commands_refused();
  const msg::VehicleLimits& l = s.limits();
  p.limits.speed_m_s = l.speed_m_s();
  p.limits.vertical_speed_m_s = l.vertical_speed_m_s();
  p.limits.acceleration_m_s2 = l.acceleration_m_s2();
  p.limits.volume_min_m[0] = l.volume_min_m().x();
  p.limits.volume_min_m[1] = l.volume_min_m().y();
  p.limits.volume_min_m[2] = l.volume_min_m().z();
  p.limits.volume_max_m[0] = l.volume_max_m().x();
  p.limits.volume_max_m[1] = l.volume_max_m().y();
  p.limits.volume_max_m[2] = l.volume_max_m().z();
  p.limits.period_s = l.period_s();
  p.trajectory_handle = s.trajectory_issuer() <= 0xFFFF ? static_cast<std::uint16_t>(s.trajectory_issuer()) : 0;
  p.trajectory_started_step = s.trajectory_started_ns() ? step_of(s.trajectory_started_ns()) : 0;
  p.trajectory_completed = s.trajectory_completed();
  copy_text(p.vehicle_type, sizeof p.vehicle_type, s.vehicle_type().to_string());
  std::uint8_t buf[fw::kMaxStatusBytes];
  const std::size_t n = fw::encode(p, buf, sizeof buf);
  if (n == 0 ||
      !link_budget_.admit(fw::LinkTraffic::kStatus, static_cast<std::uint32_t>(n), now_ms(), news != last_status_news_)) {
    return;  // tried again with the next status
  }
  last_status_news_ = news;
  transmit(buf, n);
}

std::uint32_t XbeeLink::step_of(std::uint64_t stamp_ns) const {
  if (stamp_ns <= epoch_ns_) return 0;
  return static_cast<std::uint32_t>(std::llround(static_cast<double>(stamp_ns - epoch_ns_) * 1e-9 / period_s_));
}

std::uint64_t XbeeLink::stamp_of(std::uint32_t step) const {
  return epoch_ns_ + static_cast<std::uint64_t>(std::llround(static_cast<double>(step) * period_s_ * 1e9));
}

}  // namespace swarm::agent
