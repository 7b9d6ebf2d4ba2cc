// The identities of a secured launch, from the folder scripts/make-certs.sh wrote: the ground
// station's (gs/), the bridge's (bridge/) and the vehicles' (vehicles-A-B/ or vehicles-A/), each
// checked (idl::check_security_dir) before anything starts.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace swarm::gs {

class Credentials {
 public:
  // root: the make-certs.sh output folder. Throws std::runtime_error if it is not one.
  explicit Credentials(std::string root);
  // The root of the identity folder `dir` (its parent), for a launch given --secure ROOT/gs.
  static std::string root_of_identity(const std::string& dir);

  const std::string& root() const { return root_; }
  // Each checked; throws idl::DdsError naming the file, or std::runtime_error when no identity
  // covers the ids (with the make-certs.sh line that would make one).
  std::string ground_station() const;
  std::string bridge() const;
  std::string vehicles(const std::vector<std::uint16_t>& ids) const;

 private:
  std::string root_;
};

}  // namespace swarm::gs
