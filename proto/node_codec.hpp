#pragma once
// Coefficient payloads (PROTOCOL.md §4): the nodes of a NodeBatch and the level-0
// approximation of Opened, made compressible and then zstd-compressed.
//
// A node block, before zstd: nodes grouped by level (ascending), each group
//
//   u8 level, varint count, count varints: Morton-code deltas of the node positions (sorted),
//   then the 7·count coefficients, subband-major (all code-1 values, then code-2, …), each
//   zigzag-coded to u32 (f32 lossless: the IEEE bits) and byte-plane shuffled (all first
//   bytes, then all second bytes, …).
//
// Lossless by default. With a quantization step q > 0 (the documented lossy mode) each
// coefficient c travels as round(c / q) and comes back as that integer times q (rounded to
// the nearest integer for int32 streams).

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "common/wavelet/node_set.hpp"
#include "common/wavelet/wavelet_layout.hpp"
#include "proto/wire.hpp"

namespace fovea::proto {

/// Most nodes one NodeBatch may carry.
constexpr std::uint32_t max_batch_nodes = 65536;

/// Largest decompressed node block of `count` nodes (PROTOCOL.md §4.1): 39 bytes a node (28 of
/// coefficients, at most 9 of position delta, slack) plus 256 for the level headers. A zstd frame
/// claiming more is refused before anything is allocated.
constexpr std::size_t max_node_block_bytes(std::uint32_t count) {
    return std::size_t{count} * 39 + 256;
}

/// Morton code of a position with coordinates in [0, 2^21): bit i of x goes to bit 3i, of y to
/// bit 3i + 1, of z to bit 3i + 2.
std::uint64_t morton_code(const common::Position3& p);
/// The position of a Morton code below 2^63 (the inverse of morton_code).
common::Position3 morton_position(std::uint64_t code);

/// Nodes decoded from a batch: keys and, for key i, coefficients [7i, 7i + 7) (subband
/// index = code − 1, as in wavelet_layout.hpp).
template <common::Coefficient C>
struct NodeBlock {
    std::vector<common::NodeKey> keys;
    std::vector<C> coefficients;
};

/// Encodes nodes (in any order; the block is sorted per level) into a zstd-compressed payload.
/// keys.size() <= max_batch_nodes, coefficients.size() == 7 · keys.size(), no key twice, levels
/// < 16 and coordinates < 2^20 (all checked). quantization_step 0 = lossless, > 0 = lossy
/// (finite). zstd_level 1..19. Thread safety: safe from many threads (scratch is per thread).
template <common::Coefficient C>
std::vector<std::uint8_t> encode_node_block(std::span<const common::NodeKey> keys,
                                            std::span<const C> coefficients,
                                            double quantization_step = 0, int zstd_level = 1);

/// Decodes a node-block payload that must hold exactly `expected_count` nodes, each inside
/// the layout's padded node grids and none twice. Never allocates more than the count allows.
/// quantization_step 0 = lossless, > 0 = the step the batch was quantized with. Keys come out
/// per level ascending, each level in Morton order. On a failure `out` is partly filled.
template <common::Coefficient C>
DecodeStatus decode_node_block(std::span<const std::uint8_t> payload, std::uint32_t expected_count,
                               const common::WaveletLayout& layout, double quantization_step,
                               NodeBlock<C>& out, std::string* why = nullptr);

/// A plain run of coefficients (the level-0 approximation), zigzag + shuffle + zstd, lossless.
/// values.size() <= max_approximation_cells.
template <common::Coefficient C>
std::vector<std::uint8_t> encode_coefficients(std::span<const C> values, int zstd_level = 1);
/// Decodes exactly `expected_count` coefficients (<= max_approximation_cells, else too_large).
template <common::Coefficient C>
DecodeStatus decode_coefficients(std::span<const std::uint8_t> payload, std::size_t expected_count,
                                 std::vector<C>& out, std::string* why = nullptr);

/// Thin checked wrappers over zstd's one-shot API (a context kept per thread, so a call costs
/// no allocation). Compresses `data` into one frame that states its content size.
std::vector<std::uint8_t> zstd_compress(std::span<const std::uint8_t> data, int level);
/// Decompresses a single zstd frame whose content size must be stated and <= max_bytes.
DecodeStatus zstd_decompress(std::span<const std::uint8_t> data, std::size_t max_bytes,
                             std::vector<std::uint8_t>& out, std::string* why = nullptr);

}  // namespace fovea::proto
