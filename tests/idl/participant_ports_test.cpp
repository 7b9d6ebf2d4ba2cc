// Participants' unicast ports planned past Fast DDS's 101 per host and domain: the plan itself,
// and real participants that start, and discover each other, while the first 111 ids are taken.
#include "swarm/idl/participant_ports.hpp"

#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <set>
#include <thread>
#include <vector>

#include "swarm/idl/dds.hpp"

namespace swarm::idl {
namespace {

using eprosima::fastrtps::rtps::PortParameters;

TEST(ParticipantPorts, FollowFastDdsDefaults) {
  const PortParameters p;
  EXPECT_EQ(participant_ports(p, 0, 0), std::make_pair(7410L, 7411L));
  EXPECT_EQ(participant_ports(p, 2, 5), std::make_pair(7920L, 7921L));
  EXPECT_TRUE(multicast_port(p, 7400));
  EXPECT_TRUE(multicast_port(p, 7401));
  EXPECT_TRUE(multicast_port(p, 7650));
  EXPECT_TRUE(multicast_port(p, 7651));
  EXPECT_FALSE(multicast_port(p, 7410));
  EXPECT_FALSE(multicast_port(p, 7652));
  EXPECT_FALSE(multicast_port(p, 7399));
}

TEST(ParticipantPorts, TheFirstFreeIdPastTheTakenAndTheNextDomainsDiscoveryPorts) {
  const PortParameters p;
  EXPECT_EQ(first_free_participant_id(p, 0, [](long) { return true; }), 0);
  // Ids 0-4 taken (either of their ports is enough).
  EXPECT_EQ(first_free_participant_id(p, 0, [](long port) { return port > 7419; }), 5);
  // Past Fast DDS's own 101: every id up to 119 taken, and 120 would be 7650/7651, domain 1's.
  EXPECT_EQ(first_free_participant_id(p, 0, [](long port) { return port > 7649; }), 121);
  std::set<int> ids;
  for (int taken = 0; taken < 400; ++taken) {
    const auto id = first_free_participant_id(
        p, 0, [&](long port) { return port >= participant_ports(p, 0, taken).first; });
    if (!id) break;
    ids.insert(*id);
  }
  EXPECT_EQ(ids.size(), static_cast<std::size_t>(kParticipantIds - 1));
  EXPECT_EQ(ids.count(120), 0u);
  EXPECT_EQ(first_free_participant_id(p, 0, [](long) { return false; }), std::nullopt);
  // Domain 232's ports (65410 + 2i) reach 65535 at i = 62, before the ids run out: none past it.
  EXPECT_EQ(first_free_participant_id(p, 232, [&](long port) { return port >= 65534; }), 62);
  EXPECT_EQ(first_free_participant_id(p, 232, [&](long port) { return port > 65535; }),
            std::nullopt);
}

// UDP sockets holding ports (without sharing them), closed when it goes.
class HeldPorts {
 public:
  bool hold(long port) {
    const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_ANY);
    if (fd < 0 || ::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
      if (fd >= 0) ::close(fd);
      return false;
    }
    fds_.push_back(fd);
    return true;
  }
  void release() {
    for (int fd : fds_) ::close(fd);
    fds_.clear();
  }
  ~HeldPorts() { release(); }

 private:
  std::vector<int> fds_;
};

struct Heard : dds::DomainParticipantListener {
  std::atomic<int> participants{0};
  void on_participant_discovery(
      dds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    if (info.status == eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT)
      ++participants;
  }
};

// A domain of 3-11 (participant_test takes 12 down, the benches 21-30) whose first `ids`
// participant ids this test holds both ports of (not the multicast ones, which no participant takes).
int hold_first_ids(HeldPorts& held, int ids) {
  const PortParameters p;
  for (int domain = 3; domain <= 11; ++domain) {
    bool all = true;
    for (int id = 0; id < ids && all; ++id) {
      const auto [discovery, user] = participant_ports(p, domain, id);
      if (multicast_port(p, discovery)) continue;  // never a participant's
      all = held.hold(discovery) && held.hold(user);
    }
    if (all) return domain;
    held.release();
  }
  return -1;
}

TEST(ParticipantPorts, ParticipantsPastTheFirst111IdsStartAndDiscoverEachOther) {
  load_qos_profiles();
  HeldPorts held;
  const int domain = hold_first_ids(held, 111);
  ASSERT_GE(domain, 0) << "no domain of 3-11 had its first 111 participant ids free";
  Heard heard;
  Participant first(domain, "ports test 1", &heard);
  Participant second(domain, "ports test 2");
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (heard.participants == 0 && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(heard.participants, 1);
}

TEST(ParticipantPorts, AParticipantWithNoIdLeftIsAnError) {
  load_qos_profiles();
  HeldPorts held;
  const int domain = hold_first_ids(held, kParticipantIds);
  ASSERT_GE(domain, 0) << "no domain of 3-11 had its participant ids free";
  EXPECT_THROW(Participant(domain, "ports test"), DdsError);
}

}  // namespace
}  // namespace swarm::idl
