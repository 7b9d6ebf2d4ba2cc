#include "swarm/idl/discovery_server.hpp"

#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include "swarm/idl/dds.hpp"

namespace swarm::idl {

namespace rtps = eprosima::fastrtps::rtps;

DiscoveryServerParticipant::DiscoveryServerParticipant(
    int domain, const DiscoveryServerAddress& listen,
    const std::vector<DiscoveryServerAddress>& peers, dds::DomainParticipantListener* listener) {
  load_qos_profiles();
  auto* factory = dds::DomainParticipantFactory::get_instance();
  dds::DomainParticipantQos qos;
  factory->get_participant_qos_from_profile("swarm_participant", qos);
  qos.name("swarm discovery server " + std::to_string(listen.id));
  DiscoveryConfig others;
  others.mode = DiscoveryConfig::Mode::kServer;
  others.servers = peers;
  apply_discovery(qos, others);  // the servers it connects to, as a client would
  auto& builtin = qos.wire_protocol().builtin;
  builtin.discovery_config.discoveryProtocol = rtps::DiscoveryProtocol_t::SERVER;
  rtps::get_server_client_default_guidPrefix(listen.id, qos.wire_protocol().prefix);
  rtps::Locator_t locator;
  rtps::IPLocator::createLocator(LOCATOR_KIND_UDPv4, listen.address, listen.port, locator);
  builtin.metatrafficUnicastLocatorList.clear();
  builtin.metatrafficUnicastLocatorList.push_back(locator);
  // A server's listening port is never moved to a free one: Fast DDS refuses to create it.
  participant_ = factory->create_participant(domain, qos, listener, dds::StatusMask::none());
  if (!participant_) {
    throw DdsError("cannot start Discovery Server " + std::to_string(listen.id) + " on " +
                   listen.text() + " (domain " + std::to_string(domain) +
                   "): the UDP port is taken, or " + listen.host +
                   " is not an address of this host");
  }
}

DiscoveryServerParticipant::~DiscoveryServerParticipant() {
  participant_->delete_contained_entities();
  dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

}  // namespace swarm::idl
