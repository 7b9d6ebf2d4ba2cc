// Small measurements the benchmarks share: a process's CPU time and memory from /proc, and the
// percentile of a sample set.
#pragma once

#include <sys/types.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

namespace swarm::bench {

// utime + stime [s] and resident set [MiB] of a process (zeros once it is gone).
struct Usage {
  double cpu_s = 0;
  double rss_mib = 0;
};

inline Usage usage(pid_t pid) {
  Usage u;
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (stat.empty()) return u;
  std::istringstream rest(stat.substr(stat.rfind(')') + 2));
  std::string field;
  unsigned long long utime = 0, stime = 0, rss_pages = 0;
  for (int i = 3; i <= 24 && rest >> field; ++i) {
    if (i == 14) utime = std::stoull(field);
    if (i == 15) stime = std::stoull(field);
    if (i == 24) rss_pages = std::stoull(field);
  }
  u.cpu_s = static_cast<double>(utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
  u.rss_mib =
      static_cast<double>(rss_pages) * static_cast<double>(::sysconf(_SC_PAGESIZE)) / 1048576.0;
  return u;
}

// The sample at rank p (0-1) of the sorted set, or `if_empty`.
inline double percentile(std::vector<double> v, double p, double if_empty) {
  if (v.empty()) return if_empty;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

}  // namespace swarm::bench
