#include "swarm/idl/discovery.hpp"

#include <arpa/inet.h>
#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastrtps/utils/IPLocator.h>
#include <netdb.h>

#include <cstdlib>
#include <mutex>

namespace swarm::idl {

namespace rtps = eprosima::fastrtps::rtps;

std::string DiscoveryServerAddress::text() const { return host + ":" + std::to_string(port); }

std::string DiscoveryConfig::servers_text() const {
  if (servers.empty()) return "";
  std::vector<std::string> items(static_cast<std::size_t>(servers.back().id) + 1);
  for (const auto& s : servers) items[static_cast<std::size_t>(s.id)] = s.text();
  std::string out = items.front();
  for (std::size_t i = 1; i < items.size(); ++i) out += "," + items[i];
  return out;
}

namespace {

std::string resolve_ipv4(const std::string& host, const std::string& where,
                         const std::string& item) {
  in_addr literal{};
  if (::inet_pton(AF_INET, host.c_str(), &literal) == 1) return host;
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* found = nullptr;
  const int rc = ::getaddrinfo(host.c_str(), nullptr, &hints, &found);
  if (rc != 0 || !found) {
    throw DiscoveryError(where, "server \"" + item + "\": " + host +
                                    " is neither an IPv4 address nor a name this host resolves (" +
                                    ::gai_strerror(rc) + ")");
  }
  char text[INET_ADDRSTRLEN] = {};
  ::inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in*>(found->ai_addr)->sin_addr, text,
              sizeof text);
  ::freeaddrinfo(found);
  return text;
}

DiscoveryServerAddress parse_server(const std::string& item, int id, const std::string& where) {
  DiscoveryServerAddress s;
  s.id = id;
  const auto colon = item.rfind(':');
  s.host = item.substr(0, colon);
  if (s.host.empty()) throw DiscoveryError(where, "server \"" + item + "\" has no host");
  s.port = kDefaultDiscoveryServerPort;
  if (colon != std::string::npos) {
    const std::string port = item.substr(colon + 1);
    char* end = nullptr;
    const long p = std::strtol(port.c_str(), &end, 10);
    if (port.empty() || *end != '\0' || p < 1 || p > 65535) {
      throw DiscoveryError(where,
                           "server \"" + item + "\": the port \"" + port + "\" is not 1-65535");
    }
    s.port = static_cast<std::uint16_t>(p);
  }
  s.address = resolve_ipv4(s.host, where, item);
  return s;
}

const char* env(const char* name) {
  const char* v = std::getenv(name);
  return v && *v ? v : nullptr;
}

}  // namespace

std::vector<DiscoveryServerAddress> parse_discovery_servers(const std::string& text,
                                                            const std::string& where) {
  std::vector<DiscoveryServerAddress> out;
  int id = 0;
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t end = text.find_first_of(",;", begin);
    const std::string item =
        text.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
    if (item.find_first_of(" \t") != std::string::npos) {
      throw DiscoveryError(where, "server \"" + item + "\" holds a space");
    }
    if (!item.empty()) {
      if (id > 255) throw DiscoveryError(where, "more than 256 server ids (0-255)");
      out.push_back(parse_server(item, id, where));
    }
    ++id;
    if (end == std::string::npos) break;
    begin = end + 1;
  }
  if (out.empty()) throw DiscoveryError(where, "no server in \"" + text + "\"");
  return out;
}

DiscoveryConfig discovery_config(const std::string& mode, const std::string& servers,
                                 const std::string& where) {
  DiscoveryConfig c;
  c.source = where;
  if (mode == "simple") {
    if (!servers.empty()) {
      throw DiscoveryError(where, "servers given (" + servers + ") for simple discovery");
    }
    return c;
  }
  if (mode != "server" && !mode.empty()) {
    throw DiscoveryError(where, "discovery \"" + mode + "\" is neither simple nor server");
  }
  c.mode = DiscoveryConfig::Mode::kServer;
  if (!servers.empty()) {
    c.servers = parse_discovery_servers(servers, where);
  } else if (const char* ours = env("SWARM_DISCOVERY_SERVER")) {
    c.servers = parse_discovery_servers(ours, "SWARM_DISCOVERY_SERVER");
  } else if (const char* ros = env("ROS_DISCOVERY_SERVER")) {
    c.servers = parse_discovery_servers(ros, "ROS_DISCOVERY_SERVER");
  } else {
    c.servers = parse_discovery_servers("127.0.0.1", where);
  }
  return c;
}

DiscoveryConfig discovery_from_environment() {
  if (const char* mode = env("SWARM_DISCOVERY")) {
    return discovery_config(mode, "", "SWARM_DISCOVERY");
  }
  for (const char* name : {"SWARM_DISCOVERY_SERVER", "ROS_DISCOVERY_SERVER"}) {
    if (const char* v = env(name)) return discovery_config("server", v, name);
  }
  return {};
}

namespace {
std::mutex& slot_mutex() {
  static std::mutex m;
  return m;
}
std::optional<DiscoveryConfig>& slot() {
  static std::optional<DiscoveryConfig> s;
  return s;
}
}  // namespace

void set_process_discovery(const DiscoveryConfig& config) {
  std::lock_guard<std::mutex> lock(slot_mutex());
  slot() = config;
  // With SIMPLE, Fast DDS would still obey the variable: once simple discovery is chosen, it goes
  // (here, at start-up, before any participant or thread reads the environment).
  if (!config.server()) ::unsetenv("ROS_DISCOVERY_SERVER");
}

const DiscoveryConfig& process_discovery() {
  std::lock_guard<std::mutex> lock(slot_mutex());
  if (!slot()) slot() = discovery_from_environment();
  return *slot();
}

std::optional<DiscoveryError> use_discovery(const std::string& mode, const std::string& servers) {
  try {
    set_process_discovery(mode.empty() && servers.empty()
                              ? discovery_from_environment()
                              : discovery_config(mode, servers, "--discovery"));
  } catch (const DiscoveryError& e) {
    return e;
  }
  return std::nullopt;
}

std::vector<std::string> discovery_arguments(const DiscoveryConfig& config) {
  if (!config.server()) return {"--discovery", "simple"};
  return {"--discovery", "server", "--discovery-server", config.servers_text()};
}

void apply_discovery(eprosima::fastdds::dds::DomainParticipantQos& qos,
                     const DiscoveryConfig& config) {
  auto& d = qos.wire_protocol().builtin.discovery_config;
  if (!config.server()) {
    d.discoveryProtocol = rtps::DiscoveryProtocol_t::SIMPLE;
    return;
  }
  d.discoveryProtocol = rtps::DiscoveryProtocol_t::CLIENT;
  d.m_DiscoveryServers.clear();
  for (const auto& s : config.servers) {
    rtps::RemoteServerAttributes remote;
    rtps::get_server_client_default_guidPrefix(s.id, remote.guidPrefix);
    rtps::Locator_t locator;
    rtps::IPLocator::createLocator(LOCATOR_KIND_UDPv4, s.address, s.port, locator);
    remote.metatrafficUnicastLocatorList.push_back(locator);
    d.m_DiscoveryServers.push_back(remote);
  }
}

}  // namespace swarm::idl
