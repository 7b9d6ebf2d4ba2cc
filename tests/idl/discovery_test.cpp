// The discovery setting: server lists as Fast DDS's ROS_DISCOVERY_SERVER writes them, where a
// setting comes from (option, scenario, environment), and what the participant's QoS becomes.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <functional>
#include <map>
#include <optional>
#include <string>

#include "swarm/idl/discovery.hpp"

namespace swarm::idl {
namespace {

namespace rtps = eprosima::fastrtps::rtps;

// Sets environment variables for one test and puts back what was there.
class DiscoveryEnvironment : public ::testing::Test {
 protected:
  void set(const char* name, const char* value) {
    if (!saved_.count(name)) {
      const char* old = std::getenv(name);
      saved_[name] = old ? std::optional<std::string>(old) : std::nullopt;
    }
    if (value) {
      ::setenv(name, value, 1);
    } else {
      ::unsetenv(name);
    }
  }
  void SetUp() override {
    for (const char* n : {"SWARM_DISCOVERY", "SWARM_DISCOVERY_SERVER", "ROS_DISCOVERY_SERVER"})
      set(n, nullptr);
  }
  void TearDown() override {
    for (const auto& [name, value] : saved_) {
      if (value) {
        ::setenv(name.c_str(), value->c_str(), 1);
      } else {
        ::unsetenv(name.c_str());
      }
    }
  }

 private:
  std::map<std::string, std::optional<std::string>> saved_;
};

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const DiscoveryError& e) {
    return e.where() + " | " + e.what();
  }
  return "";
}

TEST(DiscoveryServers, ThePositionIsTheIdAndThePortDefaultsTo11811) {
  const auto s = parse_discovery_servers("127.0.0.1:11900;;localhost,10.1.2.3:7", "--x");
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].id, 0);
  EXPECT_EQ(s[0].address, "127.0.0.1");
  EXPECT_EQ(s[0].port, 11900);
  EXPECT_EQ(s[1].id, 2);  // the empty item keeps id 1 free
  EXPECT_EQ(s[1].host, "localhost");
  EXPECT_EQ(s[1].address, "127.0.0.1");
  EXPECT_EQ(s[1].port, kDefaultDiscoveryServerPort);
  EXPECT_EQ(s[2].id, 3);
  EXPECT_EQ(s[2].port, 7);
  DiscoveryConfig c;
  c.mode = DiscoveryConfig::Mode::kServer;
  c.servers = s;
  EXPECT_EQ(c.servers_text(), "127.0.0.1:11900,,localhost:11811,10.1.2.3:7");
  EXPECT_EQ(parse_discovery_servers(c.servers_text(), "again"), s);
}

TEST(DiscoveryServers, BadItemsAreNamed) {
  const auto bad = [](const std::string& text) {
    return error_of([&] { parse_discovery_servers(text, "--discovery-server"); });
  };
  EXPECT_NE(bad("127.0.0.1:0").find("\"127.0.0.1:0\": the port \"0\" is not 1-65535"),
            std::string::npos);
  EXPECT_NE(bad("127.0.0.1:70000").find("not 1-65535"), std::string::npos);
  EXPECT_NE(bad("127.0.0.1:x").find("the port \"x\""), std::string::npos);
  EXPECT_NE(bad(":11811").find("has no host"), std::string::npos);
  EXPECT_NE(bad("no-such-host.invalid").find("neither an IPv4 address nor a name"),
            std::string::npos);
  EXPECT_NE(bad("127.0.0.1, 127.0.0.2").find("holds a space"), std::string::npos);
  EXPECT_NE(bad(",;").find("no server"), std::string::npos);
  EXPECT_NE(bad(std::string(256, ',') + "127.0.0.1").find("0-255"), std::string::npos);
  EXPECT_EQ(bad("127.0.0.1").size(), 0u);
  EXPECT_EQ(bad("127.0.0.1:0").rfind("--discovery-server | ", 0), 0u);
}

TEST_F(DiscoveryEnvironment, OptionsWinOverTheEnvironment) {
  set("SWARM_DISCOVERY_SERVER", "127.0.0.1:11901");
  EXPECT_FALSE(discovery_config("simple", "", "--discovery").server());
  EXPECT_EQ(discovery_config("", "127.0.0.1:11902", "--discovery").servers_text(),
            "127.0.0.1:11902");
  // server without a list: the environment's, else Fast DDS's default.
  EXPECT_EQ(discovery_config("server", "", "--discovery").servers_text(), "127.0.0.1:11901");
  set("SWARM_DISCOVERY_SERVER", nullptr);
  EXPECT_EQ(discovery_config("server", "", "--discovery").servers_text(), "127.0.0.1:11811");
  EXPECT_NE(error_of([] {
              discovery_config("simple", "127.0.0.1", "--discovery");
            }).find("servers given (127.0.0.1) for simple discovery"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              discovery_config("multicast", "", "scenario");
            }).find("scenario | scenario: discovery \"multicast\" is neither simple nor server"),
            std::string::npos);
}

TEST_F(DiscoveryEnvironment, TheEnvironmentFollowsRosDiscoveryServer) {
  EXPECT_FALSE(discovery_from_environment().server());
  set("ROS_DISCOVERY_SERVER", ";127.0.0.1:11903");
  DiscoveryConfig c = discovery_from_environment();
  ASSERT_TRUE(c.server());
  EXPECT_EQ(c.source, "ROS_DISCOVERY_SERVER");
  ASSERT_EQ(c.servers.size(), 1u);
  EXPECT_EQ(c.servers[0].id, 1);
  set("SWARM_DISCOVERY_SERVER", "127.0.0.1:11904");  // ours first
  c = discovery_from_environment();
  EXPECT_EQ(c.source, "SWARM_DISCOVERY_SERVER");
  EXPECT_EQ(c.servers_text(), "127.0.0.1:11904");
  set("SWARM_DISCOVERY", "simple");  // and the mode before both
  EXPECT_FALSE(discovery_from_environment().server());
  set("SWARM_DISCOVERY_SERVER", "127.0.0.1:0");
  set("SWARM_DISCOVERY", nullptr);
  EXPECT_EQ(error_of([] { discovery_from_environment(); }).rfind("SWARM_DISCOVERY_SERVER | ", 0),
            0u);
  const auto e = use_discovery("", "");
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->where(), "SWARM_DISCOVERY_SERVER");
}

// Simple discovery chosen: Fast DDS must not turn the participant into a client of
// $ROS_DISCOVERY_SERVER behind the program's back.
TEST_F(DiscoveryEnvironment, SimpleDiscoveryDropsRosDiscoveryServer) {
  set("ROS_DISCOVERY_SERVER", "127.0.0.1:11905");
  ASSERT_FALSE(use_discovery("simple", "").has_value());
  EXPECT_EQ(std::getenv("ROS_DISCOVERY_SERVER"), nullptr);
  EXPECT_FALSE(process_discovery().server());
  eprosima::fastdds::dds::DomainParticipantQos qos;
  qos.wire_protocol().builtin.discovery_config.discoveryProtocol =
      rtps::DiscoveryProtocol_t::CLIENT;
  apply_discovery(qos, process_discovery());
  EXPECT_EQ(qos.wire_protocol().builtin.discovery_config.discoveryProtocol,
            rtps::DiscoveryProtocol_t::SIMPLE);
}

TEST(ApplyDiscovery, AClientKnowsEachServerByItsPrefixAndLocator) {
  DiscoveryConfig c = discovery_config("server", "127.0.0.1:11906,;127.0.0.2:11907", "test");
  eprosima::fastdds::dds::DomainParticipantQos qos;
  apply_discovery(qos, c);
  const auto& d = qos.wire_protocol().builtin.discovery_config;
  EXPECT_EQ(d.discoveryProtocol, rtps::DiscoveryProtocol_t::CLIENT);
  ASSERT_EQ(d.m_DiscoveryServers.size(), 2u);
  rtps::GuidPrefix_t id2;
  rtps::get_server_client_default_guidPrefix(2, id2);
  const auto& second = d.m_DiscoveryServers.back();
  EXPECT_EQ(second.guidPrefix, id2);
  ASSERT_EQ(second.metatrafficUnicastLocatorList.size(), 1u);
  const rtps::Locator_t& l = *second.metatrafficUnicastLocatorList.begin();
  EXPECT_EQ(l.port, 11907u);
  EXPECT_EQ(l.address[12], 127);
  EXPECT_EQ(l.address[15], 2);
}

}  // namespace
}  // namespace swarm::idl
