#pragma once
// A static-partition parallel loop over an index range, on std::thread.
//
// The transform and the renderers split their work into independent slabs (planes, rows,
// tiles); this runs them on every core. Deterministic by construction: each index is handled
// exactly once and the split does not change results, so one thread equals N threads.

#include <cstdint>
#include <functional>

namespace fovea::common {

/// Number of worker threads parallel_for uses by default: the hardware concurrency (>= 1),
/// or FOVEA_THREADS from the environment when set to a positive integer.
int default_thread_count();

/// Calls body(begin_i, end_i) on disjoint chunks covering [begin, end), on up to `threads`
/// threads (0 = default_thread_count()). Returns when all chunks are done; the first exception
/// thrown by a chunk is rethrown here. Thread safety: body must be safe to call concurrently on
/// disjoint chunks.
void parallel_for(std::int64_t begin, std::int64_t end,
                  const std::function<void(std::int64_t, std::int64_t)>& body, int threads = 0);

}  // namespace fovea::common
