#pragma once
// What this process holds in memory, as Linux reports it (/proc/self/smaps_rollup): for the
// memory figures the clients log, where a user's "how much does it take" is the private part —
// the shared libraries' pages count once for every process that maps them.

#include <cstdint>
#include <optional>

namespace fovea::common {

struct ProcessMemory {
    std::uint64_t rss_bytes = 0;      ///< resident, shared pages included
    std::uint64_t pss_bytes = 0;      ///< resident, each shared page divided among its sharers
    std::uint64_t private_bytes = 0;  ///< resident and in no other process (clean + dirty)
    std::uint64_t anonymous_bytes = 0;  ///< heap, stacks and anonymous maps: the data itself
};

/// Nothing where /proc/self/smaps_rollup cannot be read (not Linux, or before 4.14).
std::optional<ProcessMemory> read_process_memory();

}  // namespace fovea::common
