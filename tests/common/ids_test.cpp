// Vehicle id lists as people type them ("all", "1,3-5") and as participant names carry them.
#include <gtest/gtest.h>

#include <stdexcept>

#include "swarm/config/ids.hpp"

using swarm::config::format_ids;
using swarm::config::parse_ids;

TEST(Ids, ParsesIdsAndRanges) {
  EXPECT_TRUE(parse_ids("all").empty());
  EXPECT_EQ(parse_ids("7"), (std::vector<std::uint16_t>{7}));
  EXPECT_EQ(parse_ids("1,3-5"), (std::vector<std::uint16_t>{1, 3, 4, 5}));
  EXPECT_EQ(parse_ids("65535"), (std::vector<std::uint16_t>{65535}));
  EXPECT_EQ(parse_ids("1-100").size(), 100u);
}

TEST(Ids, RejectsWhatIsNotAnIdNamingThePart) {
  for (const char* bad : {"", "0", "65536", "x", "1,,2", "3-1", "1-", "-4", "1.5", "2 3"}) {
    try {
      parse_ids(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find('\''), std::string::npos) << e.what();
    }
  }
}

TEST(Ids, FormatIsTheInverse) {
  EXPECT_EQ(format_ids({1, 2, 3, 7, 9, 10}), "1-3,7,9-10");
  EXPECT_EQ(format_ids({}), "");
  const std::vector<std::uint16_t> ids = parse_ids("1-20,30,40-41");
  EXPECT_EQ(parse_ids(format_ids(ids)), ids);
}
