#include "swarm/idl/dds.hpp"

#include "swarm/config/config_dir.hpp"
#include "swarm/idl/participant_ports.hpp"
#include "swarm/idl/raw_type.hpp"

#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <fnmatch.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/log/StdoutErrConsumer.hpp>

#include <algorithm>
#include <cerrno>

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <stdexcept>

namespace swarm::idl {

namespace {

// Fast DDS logs to stdout by default, where the programs print their --json documents: its
// messages go to stderr, beside the programs' own.
void route_dds_log_to_stderr() {
  auto consumer = std::make_unique<dds::StdoutErrConsumer>();
  consumer->stderr_threshold(dds::Log::Kind::Info);
  dds::Log::ClearConsumers();
  dds::Log::RegisterConsumer(std::move(consumer));
}

}  // namespace

std::string qos_profile_file() {
  const char* env = std::getenv("SWARM_QOS_FILE");
  return env ? env : config::config_dir() + "/dds/swarm_qos.xml";
}

void load_qos_profiles() {
  static std::once_flag once;
  static std::string error;
  std::call_once(once, [&] {
    route_dds_log_to_stderr();
    const std::string path = qos_profile_file();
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

std::optional<std::string> instance_limit_error(std::size_t vehicles,
                                                const std::vector<std::string>& profiles) {
  namespace xml = eprosima::fastrtps::xmlparser;
  std::int32_t least = -1;
  std::string which;
  for (const std::string& profile : profiles) {
    eprosima::fastrtps::PublisherAttributes w;
    eprosima::fastrtps::SubscriberAttributes r;
    std::int32_t max = 0;
    if (xml::XMLProfileManager::fillPublisherAttributes(profile, w, false) ==
        xml::XMLP_ret::XML_OK) {
      max = w.topic.resourceLimitsQos.max_instances;
    } else if (xml::XMLProfileManager::fillSubscriberAttributes(profile, r, false) ==
               xml::XMLP_ret::XML_OK) {
      max = r.topic.resourceLimitsQos.max_instances;
    } else {
      throw DdsError("QoS profile " + profile + " is not in " + qos_profile_file());
    }
    if (max > 0 && (least < 0 || max < least)) {  // 0: unlimited
      least = max;
      which = profile;
    }
  }
  if (least < 0 || vehicles <= static_cast<std::size_t>(least)) return std::nullopt;
  return std::to_string(vehicles) + " vehicles, but a keyed topic holds at most " +
         std::to_string(least) + " (max_instances of QoS profile " + which + " in " +
         qos_profile_file() +
         "; raise it in every profile, with max_samples at least max_instances times "
         "max_samples_per_instance)";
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

namespace {

// The domain's discovery port (multicast, shared by every participant of the host) taken by a
// socket that does not share it: Fast DDS then creates the participant but it never hears the
// others, and discovery fails without a word. Typically another program's outgoing socket, when a
// domain above 101 puts the port in Linux's ephemeral range (32768-60999).
void check_discovery_port(int domain, const dds::DomainParticipantQos& qos) {
  const auto& p = qos.wire_protocol().port;
  const long port =
      static_cast<long>(p.portBase) + static_cast<long>(p.domainIDGain) * domain + p.offsetd0;
  if (port <= 0 || port > 65535)
    throw DdsError("domain " + std::to_string(domain) + " has no UDP port (" +
                   std::to_string(port) + ")");
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return;
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_ANY);
  const bool taken =
      ::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0 && errno == EADDRINUSE;
  ::close(fd);
  if (taken) {
    throw DdsError(
        "domain " + std::to_string(domain) + ": its discovery port " + std::to_string(port) +
        "/udp is held by another program that does not share it, so no participant on this host "
        "would discover the others; choose another domain" +
        (port >= 32768 ? " (at most 101: above, the ports are in the range the system gives out to "
                         "any program)"
                       : ""));
  }
}

// The participant's unicast ports, planned (participant_ports.hpp): a host holds up to
// kParticipantIds - 1 swarm participants per domain, and one past them is an error, not a
// participant that nobody ever discovers.
void plan_participant_id(int domain, dds::DomainParticipantQos& qos) {
  const auto& p = qos.wire_protocol().port;
  const auto id = first_free_participant_id(p, domain, udp_port_free);
  if (!id) {
    const auto first = participant_ports(p, domain, 0).first;
    const auto last = participant_ports(p, domain, kParticipantIds - 1).second;
    throw DdsError("domain " + std::to_string(domain) +
                   ": no participant ports free on this host: every one of the " +
                   std::to_string(kParticipantIds - 1) + " participant ids (UDP ports " +
                   std::to_string(first) + "-" + std::to_string(std::min(last, 65535L)) +
                   ") is taken; fly more vehicles per process (processes: in a scenario, --ids in "
                   "one swarm-agent) or use another host");
  }
  qos.wire_protocol().participant_id = *id;
}

}  // namespace

std::string claim_topic(std::uint16_t id) { return "swarm/claim/" + std::to_string(id); }

std::string vehicle_partition(std::uint16_t id) { return "vehicle/" + std::to_string(id); }

std::vector<std::string> vehicle_partitions(const std::vector<std::uint16_t>& ids) {
  std::vector<std::string> out;
  for (std::uint16_t id : ids) out.push_back(vehicle_partition(id));
  return out;
}

// What a reader without partitions of its own reads: "*" matches every named partition, and the
// empty name is the default one, where writers without a partition are.
namespace {
const std::vector<std::string>& every_partition() {
  static const std::vector<std::string> every{"", "*"};
  return every;
}
}  // namespace

// The participant's own listener: it keeps the partitions of every writer discovered (what
// speaks_for checks a sample's writer against) and passes each discovery on to the caller's.
class Participant::Discovery : public dds::DomainParticipantListener {
 public:
  explicit Discovery(dds::DomainParticipantListener* next) : next_(next) {}

  void on_participant_discovery(
      dds::DomainParticipant* p,
      eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    if (next_) next_->on_participant_discovery(p, std::move(info));
  }
  void on_subscriber_discovery(dds::DomainParticipant* p,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    if (next_) next_->on_subscriber_discovery(p, std::move(info));
  }
  void on_publisher_discovery(dds::DomainParticipant* p,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const dds::InstanceHandle_t handle(info.info.guid());
      if (info.status == eprosima::fastrtps::rtps::WriterDiscoveryInfo::REMOVED_WRITER) {
        writers_.erase(handle);
      } else {
        std::vector<std::string> names;
        for (const auto& n : info.info.m_qos.m_partition.names()) names.push_back(n);
        writers_[handle] = std::move(names);
      }
    }
    if (next_) next_->on_publisher_discovery(p, std::move(info));
  }

  // Whether the writer is in no partition or in one matching `partition`; empty if the writer is
  // not known (yet). Matched in place: a sample's check copies nothing (a bridge's writer may be in
  // a thousand partitions).
  std::optional<bool> writes_in(const dds::InstanceHandle_t& writer,
                                const std::string& partition) const {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = writers_.find(writer);
    if (it == writers_.end()) return std::nullopt;
    if (it->second.empty()) return true;
    for (const auto& p : it->second) {
      if (::fnmatch(p.c_str(), partition.c_str(), 0) == 0) return true;
    }
    return false;
  }

 private:
  dds::DomainParticipantListener* next_;
  mutable std::mutex mutex_;
  std::map<dds::InstanceHandle_t, std::vector<std::string>> writers_;
};

Participant::Participant(int domain, const std::string& name,
                         dds::DomainParticipantListener* listener,
                         const std::optional<SecurityFiles>& security)
    : discovery_(std::make_unique<Discovery>(listener)) {
  dds::DomainParticipantQos qos;
  auto* factory = dds::DomainParticipantFactory::get_instance();
  factory->get_participant_qos_from_profile("swarm_participant", qos);
  qos.name(name);
  const DiscoveryConfig& discovery = process_discovery();
  apply_discovery(qos, discovery);
  behind_server_ = discovery.server();
  // A client of Discovery Servers uses no multicast: the domain's discovery port is not its.
  if (!behind_server_) check_discovery_port(domain, qos);
  plan_participant_id(domain, qos);
  if (security) {
    add_security_properties(qos, *security);
    secure_ = true;
  }
  // Participant discovery reaches the listener whatever the mask; none keeps every entity status
  // with the entity, where the code polls it.
  participant_ =
      factory->create_participant(domain, qos, discovery_.get(), dds::StatusMask::none());
  if (!participant_) {
    throw DdsError("cannot create a DDS participant on domain " + std::to_string(domain) +
                   (security ? " with the identity in " + security->dir +
                                   " (Fast DDS refused it: see its log above)"
                             : "") +
                   (behind_server_ ? " as a client of Discovery Server " +
                                         discovery.servers_text() + " (" + discovery.source + ")"
                                   : ""));
  }
  try {
    publisher({});
    subscriber(every_partition());
  } catch (const DdsError&) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    throw;
  }
}

Participant::~Participant() {
  participant_->delete_contained_entities();
  dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

dds::Publisher* Participant::publisher(const std::vector<std::string>& partitions) {
  auto it = publishers_.find(partitions);
  if (it != publishers_.end()) return it->second;
  dds::PublisherQos qos = dds::PUBLISHER_QOS_DEFAULT;
  for (const auto& p : partitions) qos.partition().push_back(p.c_str());
  dds::Publisher* pub = participant_->create_publisher(qos);
  if (!pub)
    throw DdsError(
        "cannot create a publisher" +
        (partitions.empty() ? std::string() : " in partitions " + partitions.front() + "..."));
  publishers_[partitions] = pub;
  return pub;
}

dds::Subscriber* Participant::subscriber(const std::vector<std::string>& partitions) {
  auto it = subscribers_.find(partitions);
  if (it != subscribers_.end()) return it->second;
  dds::SubscriberQos qos = dds::SUBSCRIBER_QOS_DEFAULT;
  for (const auto& p : partitions) qos.partition().push_back(p.c_str());
  dds::Subscriber* sub = participant_->create_subscriber(qos);
  if (!sub)
    throw DdsError(
        "cannot create a subscriber" +
        (partitions.empty() ? std::string() : " in partitions " + partitions.front() + "..."));
  subscribers_[partitions] = sub;
  return sub;
}

dds::DataWriter* Participant::writer(dds::Topic* topic, const std::string& profile,
                                     std::shared_ptr<dds::DataWriterListener> listener,
                                     const std::vector<std::string>& partitions) {
  dds::DataWriter* w =
      publisher(partitions)->create_datawriter_with_profile(topic, profile, listener.get());
  if (!w) {
    throw DdsError(
        "cannot create a writer of " + topic->get_name() + " with QoS profile " + profile +
        (secure_
             ? " (or this identity may not publish it" +
                   (partitions.empty() ? std::string() : " in partition " + partitions.front()) +
                   ")"
             : ""));
  }
  if (listener) listeners_.push_back(std::move(listener));
  return w;
}

dds::DataReader* Participant::reader(dds::Topic* topic, const std::string& profile,
                                     std::shared_ptr<dds::DataReaderListener> listener,
                                     const std::vector<std::string>& partitions) {
  dds::DataReader* r = subscriber(partitions.empty() ? every_partition() : partitions)
                           ->create_datareader_with_profile(topic, profile, listener.get());
  if (!r) {
    throw DdsError(
        "cannot create a reader of " + topic->get_name() + " with QoS profile " + profile +
        (secure_
             ? " (or this identity may not subscribe to it" +
                   (partitions.empty() ? std::string() : " in partition " + partitions.front()) +
                   ")"
             : ""));
  }
  if (listener) listeners_.push_back(std::move(listener));
  return r;
}

bool Participant::speaks_for(const dds::SampleInfo& info, std::uint16_t vehicle) const {
  return discovery_->writes_in(info.publication_handle, vehicle_partition(vehicle))
      .value_or(!secure_);
}

dds::Topic* Participant::raw_topic(const std::string& name, const std::string& type_name,
                                   std::uint32_t max_size, bool keyed) {
  auto it = topics_.find(name);
  if (it != topics_.end()) return it->second;
  const dds::TypeSupport known = participant_->find_type(type_name);
  if (known.empty()) {
    dds::TypeSupport type(new RawPubSubType(type_name, max_size, keyed));
    if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("cannot register the raw type " + type_name);
    }
  } else if (!dynamic_cast<const RawPubSubType*>(known.get())) {
    // Samples would be decoded by the generated type into a raw buffer.
    throw DdsError(
        "type " + type_name +
        " is already used decoded by this participant: raw needs a participant of its own");
  }
  dds::Topic* t = participant_->create_topic(name, type_name, dds::TOPIC_QOS_DEFAULT);
  if (!t) throw DdsError("cannot create topic " + name);
  topics_[name] = t;
  return t;
}

}  // namespace swarm::idl
