#pragma once
// Internal to proto: the node index of a block — level groups of Morton-code deltas
// (PROTOCOL.md §4.1) — shared by the zstd node block (node_codec.cpp) and the modelled
// encoding (node_stream_codec.cpp), which code the coefficients differently.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "common/wavelet/node_set.hpp"
#include "common/wavelet/wavelet_layout.hpp"
#include "proto/byte_io.hpp"
#include "proto/wire.hpp"

namespace fovea::proto::detail {

constexpr int level_shift = 60;
constexpr std::uint64_t code_mask = (std::uint64_t{1} << level_shift) - 1;
constexpr std::int64_t coordinate_limit = std::int64_t{1} << 20;

/// round(x / step), halves away from zero, saturated to int32; NaN travels as 0.
inline std::int32_t quantize(double x, double step) {
    const double q = x / step;
    if (std::isnan(q)) return 0;
    if (q >= 2147483647.0) return std::numeric_limits<std::int32_t>::max();
    if (q <= -2147483648.0) return std::numeric_limits<std::int32_t>::min();
    return static_cast<std::int32_t>(std::llround(q));
}

/// q · step as an int32: rounded to nearest (halves away from zero), clamped to the int32 range.
inline std::int32_t dequantize_int(std::int32_t q, double step) {
    const double v = static_cast<double>(q) * step;
    if (v >= 2147483647.0) return std::numeric_limits<std::int32_t>::max();
    if (v <= -2147483648.0) return std::numeric_limits<std::int32_t>::min();
    return static_cast<std::int32_t>(std::llround(v));
}

/// The step of level ℓ in a modelled quantized block (PROTOCOL.md §4.6): Δ at the finest level
/// and 2^(3/2) times smaller at each coarser one — a level-ℓ detail reaches 8 times as many
/// voxels as a level-(ℓ+1) one, so equal squared error a voxel asks for √8 times the precision
/// — and never below 1 for integer words, where a step of 1 is exact already.
inline double level_step(double step, int level, int levels, bool integer_words) {
    const int k = levels - 1 - level;  // levels above the finest
    double s = k % 2 == 0 ? std::ldexp(step, -(3 * k) / 2)
                          : std::ldexp(step, -(3 * k + 1) / 2) * 1.4142135623730951;
    if (integer_words && s < 1) s = 1;
    return s;
}

/// (level << 60 | Morton code, index into the caller's keys), one a node.
using NodeOrder = std::vector<std::pair<std::uint64_t, std::uint32_t>>;

/// Sets `why` (when given) and returns `status`.
DecodeStatus refuse(std::string* why, DecodeStatus status, std::string text);

/// The checks both node-block decoders make of what they are asked before reading a byte: a
/// count within max_batch_nodes (too_large) and a finite step >= 0 (malformed).
DecodeStatus check_block_request(std::uint32_t expected_count, double quantization_step,
                                 std::string* why);

/// `order` = the keys sorted by level, then Morton code. Checks each key's ranges (levels
/// < 16, coordinates < 2^20) and keys.size() <= max_batch_nodes.
void sort_nodes(std::span<const common::NodeKey> keys, NodeOrder& order);
/// End of the level group that starts at g.
std::size_t group_end(const NodeOrder& order, std::size_t g);
/// Writes the group order[g, e)'s header and deltas at p (room for 11 + 10·(e − g) bytes);
/// returns the byte after them. Checks that no node comes twice.
std::uint8_t* write_group_index(std::uint8_t* p, const NodeOrder& order, std::size_t g,
                                std::size_t e);
/// Reads one group's header and deltas, appending its keys to `keys` and setting `count`.
/// Checks everything PROTOCOL.md §4.1 asks of a group, against the layout and the
/// expected_count − keys.size() nodes still allowed.
DecodeStatus read_group_index(ByteReader& r, const common::WaveletLayout& layout,
                              std::uint32_t expected_count, int& previous_level,
                              std::vector<common::NodeKey>& keys, std::size_t& count,
                              std::string* why);

}  // namespace fovea::proto::detail
