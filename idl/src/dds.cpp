#include "swarm/idl/dds.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include <cstdlib>
#include <filesystem>
#include <mutex>

namespace swarm::idl {

std::string config_dir() {
  if (const char* env = std::getenv("SWARM_CONFIG_DIR")) return env;
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path candidate = exe.parent_path().parent_path().parent_path() / "configs";
    if (std::filesystem::is_directory(candidate)) return candidate.string();
  }
  return "configs";
}

void load_qos_profiles() {
  static std::once_flag once;
  static std::string error;
  std::call_once(once, [&] {
    const char* env = std::getenv("SWARM_QOS_FILE");
    const std::string path = env ? env : config_dir() + "/dds/swarm_qos.xml";
    if (!std::filesystem::is_regular_file(path)) {
      error = "QoS profile file " + path + " not found (set SWARM_QOS_FILE)";
      return;
    }
    if (dds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(path) !=
        ReturnCode_t::RETCODE_OK) {
      error = "QoS profile file " + path + " was rejected by Fast DDS";
    }
  });
  if (!error.empty()) throw DdsError(error);
}

int default_domain() {
  const char* env = std::getenv("SWARM_DOMAIN");
  if (!env || !*env) return 0;
  char* end = nullptr;
  const long d = std::strtol(env, &end, 10);
  if (*end != '\0' || d < 0 || d > 232) {
    throw DdsError(std::string("SWARM_DOMAIN=") + env + " is not a domain id (0-232)");
  }
  return static_cast<int>(d);
}

Participant::Participant(int domain, const std::string& name,
                         dds::DomainParticipantListener* listener) {
  dds::DomainParticipantQos qos;
  auto* factory = dds::DomainParticipantFactory::get_instance();
  factory->get_participant_qos_from_profile("swarm_participant", qos);
  qos.name(name);
  // Participant discovery reaches the listener whatever the mask; none keeps every entity status
  // with the entity, where the code polls it.
  participant_ = factory->create_participant(domain, qos, listener, dds::StatusMask::none());
  if (!participant_) throw DdsError("cannot create a DDS participant on domain " + std::to_string(domain));
  publisher_ = participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  if (!publisher_ || !subscriber_) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    throw DdsError("cannot create a publisher and subscriber");
  }
}

Participant::~Participant() {
  participant_->delete_contained_entities();
  dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

dds::DataWriter* Participant::writer(dds::Topic* topic, const std::string& profile,
                                     dds::DataWriterListener* listener) {
  dds::DataWriter* w = publisher_->create_datawriter_with_profile(topic, profile, listener);
  if (!w) throw DdsError("cannot create a writer with QoS profile " + profile);
  return w;
}

dds::DataReader* Participant::reader(dds::Topic* topic, const std::string& profile,
                                     dds::DataReaderListener* listener) {
  dds::DataReader* r = subscriber_->create_datareader_with_profile(topic, profile, listener);
  if (!r) throw DdsError("cannot create a reader with QoS profile " + profile);
  return r;
}

}  // namespace swarm::idl
