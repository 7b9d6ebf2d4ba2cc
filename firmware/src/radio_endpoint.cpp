#include "swarm/firmware/radio_endpoint.hpp"

namespace swarm::fw {

void RadioEndpoint::init(const MacKey& key, std::uint16_t vehicle_id, std::uint32_t session_floor) {
  key_ = key;
  vehicle_id_ = vehicle_id;
  gate_.init(key, vehicle_id, session_floor);
  answers_ = AnswerCache{};
  counters_ = RadioEndpointCounters{};
  heartbeat_counter_ = heartbeat_session_ = 0;
}

RadioEvent RadioEndpoint::refuse(RadioEvent e, RadioRefusal why, std::uint32_t& counter) {
  ++counter;
  e.kind = RadioEventKind::kNone;
  e.refusal = why;
  return e;
}

RadioEvent RadioEndpoint::answered(RadioEvent e, AckReason reason) {
  AckBody body;
  body.accepted = false;
  body.reason = reason;
  e.reply_length = answer(e.ref, body, &e.reply);
  return e;
}

RadioEvent RadioEndpoint::receive(const std::uint8_t* rf, std::size_t length) {
  RadioEvent e;
  ReliableFrame frame;
  if (decode_reliable(rf, length, frame) != PacketError::kOk || frame.link.vehicle_id != vehicle_id_) {
    return refuse(e, RadioRefusal::kNotForUs, counters_.not_for_us);
  }
  e.ref = {frame.link.session, frame.link.sequence};
  if (frame.type == RadioPacketType::kHeartbeat) return heartbeat(e, frame);
  switch (gate_.check(frame.link.session, frame.link.sequence, frame.mac.data, frame.mac.length, frame.link.tag)) {
    case CommandVerdict::kForged: return refuse(e, RadioRefusal::kForged, counters_.forged);
    case CommandVerdict::kTooOld:
    case CommandVerdict::kStaleSession: return refuse(e, RadioRefusal::kReplayed, counters_.replayed);
    case CommandVerdict::kDuplicate: {
      e = refuse(e, RadioRefusal::kDuplicate, counters_.duplicates);
      switch (answers_.find(e.ref.session, e.ref.sequence, &e.reply, &e.reply_length)) {
        case AnswerLookup::kFound: return e;
        case AnswerLookup::kPending: e.reply_length = 0; return e;  // the answer is on its way
        case AnswerLookup::kLost: return answered(e, AckReason::kAnswerLost);
      }
      return e;
    }
    case CommandVerdict::kExecute:
      if (hook_.executing != nullptr) hook_.executing(hook_.context, gate_.session(), gate_.highest());
      answers_.expect(e.ref.session, e.ref.sequence);
      break;
  }
  if (frame.type == RadioPacketType::kCommand &&
      decode_body(frame.body, frame.body_length, e.command) == PacketError::kOk) {
    e.kind = RadioEventKind::kCommand;
    return e;
  }
  if (frame.type == RadioPacketType::kTrajectoryChunk &&
      decode_body(frame.body, frame.body_length, e.chunk) == PacketError::kOk) {
    e.kind = RadioEventKind::kChunk;
    return e;
  }
  // Authentic, but unreadable or of a kind this vehicle does not know (a newer bridge): said so,
  // or its resends would wait for an answer that never comes.
  e = refuse(e, RadioRefusal::kMalformed, counters_.malformed);
  return answered(e, AckReason::kMalformed);
}

RadioEvent RadioEndpoint::heartbeat(RadioEvent e, const ReliableFrame& frame) {
  if (!verify_tag(key_, MacDomain::kHeartbeat, vehicle_id_, frame.link.session, frame.link.sequence, frame.mac.data,
                  frame.mac.length, frame.link.tag)) {
    return refuse(e, RadioRefusal::kForged, counters_.forged);
  }
  if (frame.body_length != 0) return refuse(e, RadioRefusal::kMalformed, counters_.malformed);
  // Not before a command has established a session, nor below it; a higher one is a restarted
  // bridge (only the bridge has the key), whose heartbeats count before its first command does.
  const std::uint32_t session = frame.link.session;
  const bool fresh = gate_.has_session() && session >= gate_.session() &&
                     (session > heartbeat_session_ ||
                      (session == heartbeat_session_ && frame.link.sequence > heartbeat_counter_));
  if (!fresh) return refuse(e, RadioRefusal::kReplayed, counters_.replayed);
  heartbeat_session_ = frame.link.session;
  heartbeat_counter_ = frame.link.sequence;
  ++counters_.heartbeats;
  e.kind = RadioEventKind::kHeartbeat;
  return e;
}

std::size_t RadioEndpoint::answer(const RadioRef& ref, const AckBody& body, const std::uint8_t** bytes) {
  CommandAckPacket p;
  p.link.vehicle_id = vehicle_id_;
  p.link.session = ref.session;
  p.link.sequence = ref.sequence;
  p.body = body;
  const std::size_t n = encode(p, out_, sizeof out_);
  *bytes = out_;
  if (n == 0) return 0;
  const MacSpan span = mac_span(out_, n);
  write_tag(out_, n, compute_tag(key_, MacDomain::kAck, vehicle_id_, ref.session, ref.sequence, span.data, span.length));
  answers_.keep(ref.session, ref.sequence, out_, n);
  return n;
}

}  // namespace swarm::fw
