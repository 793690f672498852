#pragma once
// Bandwidth figures as users type them, for --bandwidth on the server and the client.

#include <cstdint>
#include <string>

namespace fovea::common {

/// Parses a bandwidth such as "100M" (100 Mbit/s), "2.5G", "800k", "10Mbps", "100Mbit/s",
/// "12MB/s" (bytes), or a plain number of bits/s; returns bits per second. Throws UsageError
/// naming the text.
std::uint64_t parse_bandwidth_bps(const std::string& text);

}  // namespace fovea::common
