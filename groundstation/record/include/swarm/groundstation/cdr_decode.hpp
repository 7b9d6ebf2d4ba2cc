// A recorded message's CDR bytes (encapsulation included) decoded with the generated type: false,
// never a crash, for bytes that are not that type.
#pragma once

#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstdint>
#include <cstring>
#include <exception>

namespace swarm::gs {

template <class PubSubType, class T>
bool decode_cdr(const std::uint8_t* data, std::size_t size, T& out) {
  static PubSubType type;  // stateless for deserialize; made once, not per message
  if (size < 4 || size > type.m_typeSize) return false;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  std::memcpy(payload.data, data, size);
  payload.length = static_cast<std::uint32_t>(size);
  try {
    return type.deserialize(&payload, &out);
  } catch (const std::exception&) {  // fastcdr throws on bytes that run out
    return false;
  }
}

}  // namespace swarm::gs
