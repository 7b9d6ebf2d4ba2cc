// A lossy, slow link between two network namespaces, in user space: what `tc qdisc ... netem loss
// 20% delay 50ms` would do, for kernels without sch_netem (this machine's). It makes a TUN device
// named --device in each namespace and relays every IP packet from one to the other, dropping
// each with probability --loss and delivering the rest --delay-ms later, in order. The caller
// gives the devices their addresses (ip -n NS addr add A peer B dev DEVICE; ip -n NS link set
// DEVICE up). Ends on SIGINT or SIGTERM, printing what it relayed as one JSON object.
//   lossy_link --ns-a gs --ns-b vehicles [--device lossy0] [--loss 0.2] [--delay-ms 50]
//              [--seed 1] [--ready-file F]
#include <fcntl.h>
#include <linux/if.h>
#include <linux/if_tun.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <deque>
#include <fstream>
#include <random>
#include <string>
#include <vector>

namespace {

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

using clock_type = std::chrono::steady_clock;

struct Options {
  std::string ns_a, ns_b, device = "lossy0", ready_file;
  double loss = 0.2, delay_ms = 50;
  unsigned seed = 1;
};

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) {
      std::fprintf(stderr, "lossy_link: %s needs a value\n", a.c_str());
      return false;
    }
    const std::string v = argv[++i];
    try {
      if (a == "--ns-a")
        o.ns_a = v;
      else if (a == "--ns-b")
        o.ns_b = v;
      else if (a == "--device")
        o.device = v;
      else if (a == "--ready-file")
        o.ready_file = v;
      else if (a == "--loss")
        o.loss = std::stod(v);
      else if (a == "--delay-ms")
        o.delay_ms = std::stod(v);
      else if (a == "--seed")
        o.seed = static_cast<unsigned>(std::stoul(v));
      else {
        std::fprintf(stderr, "lossy_link: unknown option %s\n", a.c_str());
        return false;
      }
    } catch (const std::exception&) {
      std::fprintf(stderr, "lossy_link: %s %s is not a number\n", a.c_str(), v.c_str());
      return false;
    }
  }
  if (o.ns_a.empty() || o.ns_b.empty() || o.device.size() >= IFNAMSIZ || !(o.loss >= 0) ||
      !(o.loss <= 1) || !(o.delay_ms >= 0)) {
    std::fprintf(stderr,
                 "lossy_link: --ns-a and --ns-b are required, --loss is within 0-1, --delay-ms is "
                 "not negative, --device has at most %d characters\n",
                 IFNAMSIZ - 1);
    return false;
  }
  return true;
}

// A TUN device in namespace `ns` (by name, /run/netns/NS); -1 with a message if it cannot be made.
int tun_in(const std::string& ns, const std::string& device) {
  const std::string path = "/run/netns/" + ns;
  const int nsfd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (nsfd < 0 || ::setns(nsfd, CLONE_NEWNET) != 0) {
    std::fprintf(stderr, "lossy_link: cannot enter network namespace %s: %s\n", path.c_str(),
                 std::strerror(errno));
    if (nsfd >= 0) ::close(nsfd);
    return -1;
  }
  ::close(nsfd);
  const int fd = ::open("/dev/net/tun", O_RDWR | O_CLOEXEC);
  ifreq ifr{};
  ifr.ifr_flags = IFF_TUN | IFF_NO_PI;
  std::strncpy(ifr.ifr_name, device.c_str(), IFNAMSIZ - 1);
  if (fd < 0 || ::ioctl(fd, TUNSETIFF, &ifr) != 0) {
    std::fprintf(stderr, "lossy_link: cannot make TUN device %s in %s: %s\n", device.c_str(),
                 ns.c_str(), std::strerror(errno));
    if (fd >= 0) ::close(fd);
    return -1;
  }
  return fd;
}

struct Packet {
  clock_type::time_point due;
  std::vector<unsigned char> bytes;
};

// One direction of the link.
struct Direction {
  int from = -1, to = -1;
  std::deque<Packet> queue;
  unsigned long long relayed = 0, dropped = 0, failed = 0;
};

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (!parse(argc, argv, o)) return 2;
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);
  const int a = tun_in(o.ns_a, o.device);
  const int b = a < 0 ? -1 : tun_in(o.ns_b, o.device);
  if (a < 0 || b < 0) return 1;
  if (!o.ready_file.empty()) std::ofstream(o.ready_file) << "ready\n";
  std::mt19937_64 random(o.seed);
  std::bernoulli_distribution lose(o.loss);
  const auto delay = std::chrono::duration_cast<clock_type::duration>(
      std::chrono::duration<double, std::milli>(o.delay_ms));
  Direction dirs[2];
  dirs[0].from = a, dirs[0].to = b;
  dirs[1].from = b, dirs[1].to = a;
  std::vector<unsigned char> buffer(65536);
  while (!g_stop) {
    const auto now = clock_type::now();
    int timeout_ms = 100;
    for (Direction& d : dirs) {
      while (!d.queue.empty() && d.queue.front().due <= now) {
        const Packet& p = d.queue.front();
        if (::write(d.to, p.bytes.data(), p.bytes.size()) < 0)
          ++d.failed;
        else
          ++d.relayed;
        d.queue.pop_front();
      }
      if (!d.queue.empty()) {
        const auto wait = std::chrono::ceil<std::chrono::milliseconds>(d.queue.front().due - now);
        timeout_ms = std::min<int>(timeout_ms, static_cast<int>(wait.count()));
      }
    }
    pollfd fds[2] = {{a, POLLIN, 0}, {b, POLLIN, 0}};
    if (::poll(fds, 2, timeout_ms) < 0) {
      if (errno == EINTR) continue;
      std::fprintf(stderr, "lossy_link: poll: %s\n", std::strerror(errno));
      return 1;
    }
    for (int i = 0; i < 2; ++i) {
      if (!(fds[i].revents & POLLIN)) continue;
      const ssize_t n = ::read(fds[i].fd, buffer.data(), buffer.size());
      if (n <= 0) continue;
      if (lose(random)) {
        ++dirs[i].dropped;
        continue;
      }
      dirs[i].queue.push_back({clock_type::now() + delay, {buffer.begin(), buffer.begin() + n}});
    }
  }
  std::printf(
      "{\"a_to_b\": {\"relayed\": %llu, \"dropped\": %llu, \"failed\": %llu}, "
      "\"b_to_a\": {\"relayed\": %llu, \"dropped\": %llu, \"failed\": %llu}}\n",
      dirs[0].relayed, dirs[0].dropped, dirs[0].failed, dirs[1].relayed, dirs[1].dropped,
      dirs[1].failed);
  return 0;
}
