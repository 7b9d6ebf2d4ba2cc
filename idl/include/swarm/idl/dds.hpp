// What every swarm process needs to meet on DDS: topic and QoS-profile names, loading the QoS
// profiles, the domain, and a participant that owns its publisher, subscriber, topics and every
// reader and writer it created, and deletes them all in one call.
#pragma once

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "swarm/idl/dds_error.hpp"
#include "swarm/idl/discovery.hpp"
#include "swarm/idl/security.hpp"
#include "swarm_msgsPubSubTypes.h"

namespace swarm::idl {

namespace dds = eprosima::fastdds::dds;

inline constexpr const char* kTelemetryTopic = "swarm/telemetry";
inline constexpr const char* kStatusTopic = "swarm/status";
inline constexpr const char* kCommandTopic = "swarm/command";
inline constexpr const char* kCommandAckTopic = "swarm/command_ack";
inline constexpr const char* kTrajectoryTopic = "swarm/trajectory";
inline constexpr const char* kLinkStatsTopic = "swarm/link_stats";
inline constexpr const char* kSimTruthTopic = "swarm/sim_truth";
inline constexpr const char* kHeartbeatTopic = "swarm/heartbeat";
// Where a vehicle process claims the id it flies behind a Discovery Server ("swarm/claim/7"):
// only for the server to introduce two processes that fly the same id.
std::string claim_topic(std::uint16_t id);

// Loads the QoS profiles once per process: $SWARM_QOS_FILE, else config::config_dir()/dds/swarm_qos.xml.
// Throws DdsError naming the file if it is missing or Fast DDS rejects it.
void load_qos_profiles();

// The QoS profile file load_qos_profiles() loaded (or would load).
std::string qos_profile_file();

// Keyed topics hold up to max_instances vehicles per reader or writer (Fast DDS drops the sample
// of one more, and a writer's write fails): why `vehicles` cannot fly with these profiles, naming
// the file and the smallest profile, or nullopt if they can. Throws DdsError for a profile that is
// not in the file.
std::optional<std::string> instance_limit_error(std::size_t vehicles,
                                                const std::vector<std::string>& profiles);

// The domain: $SWARM_DOMAIN, else 0. Throws DdsError if the variable is not a domain id (0-232).
int default_domain();

// The partition a vehicle's own samples go in ("vehicle/7"), and the pattern that reaches every
// vehicle's. Under DDS Security a vehicle's permissions name its partitions, so its identity can
// neither publish for another vehicle nor read another's commands; readers of the shared topics
// use "*", which also matches writers in no partition.
std::string vehicle_partition(std::uint16_t id);
std::vector<std::string> vehicle_partitions(const std::vector<std::uint16_t>& ids);
inline constexpr const char* kEveryVehicle = "vehicle/*";

class Participant {
 public:
  // listener (optional, must outlive the participant) hears about other participants. security:
  // the identity to join with (DDS Security), by default the process's (set_process_security).
  // Discovery is the process's (process_discovery()).
  Participant(int domain, const std::string& name,
              dds::DomainParticipantListener* listener = nullptr,
              const std::optional<SecurityFiles>& security = process_security());
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  // The topic of that name, registering its type on first use.
  template <class PubSubType>
  dds::Topic* topic(const std::string& name) {
    auto it = topics_.find(name);
    if (it != topics_.end()) return it->second;
    dds::TypeSupport type(new PubSubType());
    if (participant_->find_type(type.get_type_name()).empty()) type.register_type(participant_);
    dds::Topic* t = participant_->create_topic(name, type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
    if (!t) throw DdsError("cannot create topic " + name);
    topics_[name] = t;
    return t;
  }

  // The topic of that name carried as raw CDR bytes under the real type's name (raw_type.hpp). A
  // participant uses a type either raw or generated, not both.
  dds::Topic* raw_topic(const std::string& name, const std::string& type_name,
                        std::uint32_t max_size, bool keyed);

  // Writers and readers in the given partitions (none: the profile's; a publisher or subscriber
  // per set of partitions, since DDS puts partitions there). The participant holds a listener
  // until it has deleted the entity: Fast DDS calls it from its own threads until then, whoever
  // else has let go of it.
  dds::DataWriter* writer(dds::Topic* topic, const std::string& profile,
                          std::shared_ptr<dds::DataWriterListener> listener = nullptr,
                          const std::vector<std::string>& partitions = {});
  dds::DataReader* reader(dds::Topic* topic, const std::string& profile,
                          std::shared_ptr<dds::DataReaderListener> listener = nullptr,
                          const std::vector<std::string>& partitions = {});
  dds::DomainParticipant* get() { return participant_; }
  bool secure() const { return secure_; }
  // A client of Discovery Servers (process_discovery()): it hears only of the participants whose
  // endpoints match its own.
  bool behind_server() const { return behind_server_; }

  // Whether the writer of this sample may speak for that vehicle: it writes in no partition (the
  // ground station's, or anyone's on an unsecured domain) or in one that matches the vehicle's.
  // A writer not discovered yet counts as speaking for no one on a secured domain.
  bool speaks_for(const dds::SampleInfo& info, std::uint16_t vehicle) const;

 private:
  class Discovery;
  std::unique_ptr<Discovery> discovery_;
  dds::DomainParticipant* participant_ = nullptr;
  bool secure_ = false;
  bool behind_server_ = false;
  std::map<std::vector<std::string>, dds::Publisher*> publishers_;
  std::map<std::vector<std::string>, dds::Subscriber*> subscribers_;
  std::map<std::string, dds::Topic*> topics_;
  std::vector<std::shared_ptr<void>> listeners_;  // released after every entity is deleted
  dds::Publisher* publisher(const std::vector<std::string>& partitions);
  dds::Subscriber* subscriber(const std::vector<std::string>& partitions);
};

// Takes the next valid sample; false when none is left.
template <class T>
bool take_next(dds::DataReader* reader, T& sample, dds::SampleInfo* info_out = nullptr) {
  dds::SampleInfo info;
  while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
    if (info.valid_data) {
      if (info_out) *info_out = info;
      return true;
    }
  }
  return false;
}

}  // namespace swarm::idl
