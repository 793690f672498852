#pragma once
// Exact percentiles of a volume's samples, for the default display range of a transfer
// function (the data's 1st and 99th percentiles, as MR viewers take them).
//
// Definition (nearest rank): over the N finite samples sorted ascending, s_1 <= … <= s_N,
// the p-th percentile (0 <= p <= 100) is s_k with k = max(1, ceil(p / 100 · N)). NaN and ±inf
// samples are not counted: they have no place on a colour scale.
//
// Method: exact and O(N) with bounded memory for every scalar type. Integer types (u8, u16,
// i16) count a histogram of all their values. f32 maps each sample to its order-preserving
// 32-bit key and counts twice: the keys' high 16 bits, which finds the buckets holding the two
// ranks, then the low 16 bits of the samples in those two buckets only — 3 × 65536 counters
// a thread, never a copy of the samples.

#include <utility>

#include "common/volume/volume.hpp"

namespace fovea::common {

/// The nearest-rank percentiles `lo_percent` and `hi_percent` (0 <= lo <= hi <= 100) of the
/// volume's finite samples, as doubles; (0, 0) when it has none. Runs on up to `threads`
/// threads (0 = default_thread_count()); the result does not depend on the count.
std::pair<double, double> value_percentiles(const Volume& volume, double lo_percent,
                                            double hi_percent, int threads = 0);

/// The rank k (1-based) that the nearest-rank p-th percentile of n >= 1 values takes.
std::int64_t nearest_rank(double percent, std::int64_t n);

}  // namespace fovea::common
