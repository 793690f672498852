#include "common/volume/percentiles.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <vector>

#include "common/util/errors.hpp"
#include "common/util/parallel.hpp"

namespace fovea::common {

namespace {

constexpr std::size_t buckets = 65536;
using Histogram = std::vector<std::uint64_t>;

// Counts f(sample) (a bucket < `size`, or `size` to skip the sample) over all samples, in
// per-thread histograms summed at the end: the sum is the same whatever the split.
template <class T, class F>
Histogram count(std::span<const T> samples, F bucket_of, int threads, std::size_t size = buckets) {
    Histogram total(size, 0);
    std::mutex merge;
    const auto n = static_cast<std::int64_t>(samples.size());
    // Chunks of at least 4 Mi samples: a 512 KiB histogram per chunk is then noise.
    const std::int64_t chunk = std::int64_t{1} << 22;
    parallel_for(
        0, (n + chunk - 1) / chunk,
        [&](std::int64_t c0, std::int64_t c1) {
            Histogram local(size + 1, 0);
            for (std::int64_t i = c0 * chunk; i < std::min(n, c1 * chunk); ++i) {
                ++local[bucket_of(samples[static_cast<std::size_t>(i)])];
            }
            std::lock_guard lock(merge);
            for (std::size_t b = 0; b < size; ++b) total[b] += local[b];
        },
        threads);
    return total;
}

// The bucket holding rank k (1-based) and the rank's place inside it (1-based).
std::pair<std::size_t, std::uint64_t> bucket_of_rank(const Histogram& h, std::uint64_t k) {
    std::uint64_t below = 0;
    for (std::size_t b = 0; b < h.size(); ++b) {
        if (below + h[b] >= k) return {b, k - below};
        below += h[b];
    }
    FOVEA_CHECK(false && "rank beyond the histogram");
    return {0, 0};
}

// A float's bits mapped so that unsigned order is the floats' order: negative numbers have
// every bit flipped, positive ones only the sign bit.
std::uint32_t ordered_key(float v) {
    const auto u = std::bit_cast<std::uint32_t>(v);
    return (u & 0x80000000u) ? ~u : (u | 0x80000000u);
}
float from_ordered_key(std::uint32_t key) {
    const std::uint32_t u = (key & 0x80000000u) ? (key & 0x7fffffffu) : ~key;
    return std::bit_cast<float>(u);
}

template <class T>
std::pair<double, double> integer_percentiles(std::span<const T> samples, double lo, double hi,
                                              int threads) {
    static_assert(sizeof(T) <= 2);
    // i16 shifted by 32768 so that bucket order is value order.
    constexpr std::int32_t offset = std::is_signed_v<T> ? 32768 : 0;
    const Histogram h = count(
        samples, [](T v) { return static_cast<std::size_t>(std::int32_t(v) + offset); }, threads);
    const auto n = static_cast<std::int64_t>(samples.size());
    const auto at = [&](double p) {
        const auto [b, within] = bucket_of_rank(h, std::uint64_t(nearest_rank(p, n)));
        return double(std::int32_t(b) - offset);
    };
    return {at(lo), at(hi)};
}

std::pair<double, double> float_percentiles(std::span<const float> samples, double lo, double hi,
                                            int threads) {
    const Histogram high = count(
        samples,
        [](float v) { return std::isfinite(v) ? std::size_t(ordered_key(v) >> 16) : buckets; },
        threads);
    std::uint64_t finite = 0;
    for (std::uint64_t c : high) finite += c;
    if (finite == 0) return {0.0, 0.0};
    const auto [b_lo, in_lo] =
        bucket_of_rank(high, std::uint64_t(nearest_rank(lo, std::int64_t(finite))));
    const auto [b_hi, in_hi] =
        bucket_of_rank(high, std::uint64_t(nearest_rank(hi, std::int64_t(finite))));
    // One second pass for both ranks: the samples of bucket b_lo by their low 16 bits in the
    // first half of the histogram, those of b_hi in the second (the first half serves both
    // when the ranks share a bucket).
    const Histogram low = count(
        samples,
        [b_lo = b_lo, b_hi = b_hi](float v) {
            if (!std::isfinite(v)) return 2 * buckets;
            const std::uint32_t key = ordered_key(v);
            const std::size_t in = key & 0xffffu;
            if ((key >> 16) == b_lo) return in;
            if ((key >> 16) == b_hi) return buckets + in;
            return 2 * buckets;
        },
        threads, 2 * buckets);
    const auto value = [&](std::size_t b, std::uint64_t within, std::size_t half) {
        const Histogram part(low.begin() + std::ptrdiff_t(half * buckets),
                             low.begin() + std::ptrdiff_t((half + 1) * buckets));
        const auto [l, unused] = bucket_of_rank(part, within);
        return double(from_ordered_key(std::uint32_t(b << 16) | std::uint32_t(l)));
    };
    return {value(b_lo, in_lo, 0), value(b_hi, in_hi, b_hi == b_lo ? 0 : 1)};
}

}  // namespace

std::int64_t nearest_rank(double percent, std::int64_t n) {
    FOVEA_CHECK(n >= 1 && percent >= 0 && percent <= 100);
    // p · n / 100 in exact integer steps where p is a whole percent (the usual case), so that
    // 1 % of 100 is rank 1, not 2 from 1.0000000000000002.
    const double scaled = percent * double(n);
    auto k = static_cast<std::int64_t>(std::ceil(scaled / 100.0));
    if (percent == std::floor(percent)) {
        const auto whole = static_cast<std::int64_t>(percent);
        // No overflow: whole <= 100 and n <= volume_limits::max_voxels (2^31) in practice;
        // the check keeps it so for any n.
        if (n <= std::numeric_limits<std::int64_t>::max() / 128) k = (whole * n + 99) / 100;
    }
    return std::clamp<std::int64_t>(k, 1, n);
}

std::pair<double, double> value_percentiles(const Volume& volume, double lo_percent,
                                            double hi_percent, int threads) {
    if (!(lo_percent >= 0 && lo_percent <= hi_percent && hi_percent <= 100)) {
        throw UsageError("percentiles must satisfy 0 <= lo <= hi <= 100, got " +
                         std::to_string(lo_percent) + " and " + std::to_string(hi_percent));
    }
    if (volume.voxel_count() == 0) return {0.0, 0.0};
    return visit_samples(volume, [&](const auto& v) -> std::pair<double, double> {
        using T = std::decay_t<decltype(v[0])>;
        const std::span<const T> samples(v);
        if constexpr (std::is_same_v<T, float>) {
            return float_percentiles(samples, lo_percent, hi_percent, threads);
        } else {
            return integer_percentiles(samples, lo_percent, hi_percent, threads);
        }
    });
}

}  // namespace fovea::common
