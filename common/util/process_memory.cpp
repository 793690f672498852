#include "common/util/process_memory.hpp"

#include <cstdio>
#include <cstring>

namespace fovea::common {

std::optional<ProcessMemory> read_process_memory() {
    std::FILE* f = std::fopen("/proc/self/smaps_rollup", "r");
    if (f == nullptr) return std::nullopt;
    ProcessMemory m;
    bool any = false;
    char line[256];
    while (std::fgets(line, sizeof line, f) != nullptr) {
        char key[64];
        unsigned long long kib = 0;
        if (std::sscanf(line, "%63[^:]: %llu kB", key, &kib) != 2) continue;
        const std::uint64_t bytes = std::uint64_t{kib} * 1024;
        if (std::strcmp(key, "Rss") == 0) {
            m.rss_bytes = bytes;
            any = true;
        } else if (std::strcmp(key, "Pss") == 0) {
            m.pss_bytes = bytes;
        } else if (std::strcmp(key, "Private_Clean") == 0 ||
                   std::strcmp(key, "Private_Dirty") == 0) {
            m.private_bytes += bytes;
        } else if (std::strcmp(key, "Anonymous") == 0) {
            m.anonymous_bytes = bytes;
        }
    }
    std::fclose(f);
    if (!any) return std::nullopt;
    return m;
}

}  // namespace fovea::common
