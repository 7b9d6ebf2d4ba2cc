// The participant refuses a domain whose discovery port another program holds without sharing it
// (Fast DDS would create it and silently never discover anyone), and names the port.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include "swarm/idl/dds.hpp"

namespace swarm::idl {
namespace {

// Domains 1-30 are used by no other test (test_domain() hands out 31-100).
constexpr int kDomain = 7;
constexpr int kDiscoveryPort = 7400 + 250 * kDomain;

TEST(Participant, ADiscoveryPortHeldByAnotherProgramIsNamed) {
  load_qos_profiles();
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(kDiscoveryPort);
  a.sin_addr.s_addr = htonl(INADDR_ANY);
  ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a), 0) << "port " << kDiscoveryPort << " busy";
  try {
    Participant p(kDomain, "participant test");
    ADD_FAILURE() << "a participant was created on a domain it cannot discover on";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("discovery port 9150/udp is held"), std::string::npos) << e.what();
  }
  ::close(fd);
  // Once the port is free, and with two participants sharing it, all is well.
  Participant first(kDomain, "participant test 1");
  Participant second(kDomain, "participant test 2");
}

}  // namespace
}  // namespace swarm::idl
