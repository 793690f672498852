// Parsing --bandwidth and the Open cap.

#include <gtest/gtest.h>

#include "common/util/bandwidth.hpp"
#include "common/util/errors.hpp"

namespace fovea::common {
namespace {

TEST(Bandwidth, ParsesBitsAndBytesWithUnits) {
    EXPECT_EQ(parse_bandwidth_bps("100M"), 100'000'000u);
    EXPECT_EQ(parse_bandwidth_bps("100Mbit/s"), 100'000'000u);
    EXPECT_EQ(parse_bandwidth_bps("2.5G"), 2'500'000'000u);
    EXPECT_EQ(parse_bandwidth_bps("800k"), 800'000u);
    EXPECT_EQ(parse_bandwidth_bps("12MB/s"), 96'000'000u);
    EXPECT_EQ(parse_bandwidth_bps("5000"), 5000u);
    EXPECT_EQ(parse_bandwidth_bps("10Mbps"), 10'000'000u);
}

TEST(Bandwidth, RefusesNonsenseNamingTheText) {
    for (const char* bad : {"", "fast", "-1M", "10X", "1e30"}) {
        try {
            parse_bandwidth_bps(bad);
            ADD_FAILURE() << bad << " was accepted";
        } catch (const UsageError& e) {
            EXPECT_NE(std::string(e.what()).find(std::string("'") + bad + "'"), std::string::npos);
        }
    }
}

}  // namespace
}  // namespace fovea::common
