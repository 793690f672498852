#include "proto/node_codec.hpp"

#include <zstd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <memory>
#include <utility>

#include "common/util/errors.hpp"
#include "proto/byte_io.hpp"
#include "proto/node_index.hpp"

namespace fovea::proto {

namespace {

// ---------------------------------------------------------------------------------------------
// Bit tricks

/// Spreads the low 21 bits of x so bit i lands on bit 3i.
constexpr std::uint64_t spread3(std::uint64_t x) {
    x &= 0x1fffff;
    x = (x | x << 32) & 0x1f00000000ffffULL;
    x = (x | x << 16) & 0x1f0000ff0000ffULL;
    x = (x | x << 8) & 0x100f00f00f00f00fULL;
    x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
    x = (x | x << 2) & 0x1249249249249249ULL;
    return x;
}

/// The inverse of spread3: gathers bits 0, 3, 6, … into bits 0, 1, 2, ….
constexpr std::uint64_t compact3(std::uint64_t x) {
    x &= 0x1249249249249249ULL;
    x = (x ^ (x >> 2)) & 0x10c30c30c30c30c3ULL;
    x = (x ^ (x >> 4)) & 0x100f00f00f00f00fULL;
    x = (x ^ (x >> 8)) & 0x1f0000ff0000ffULL;
    x = (x ^ (x >> 16)) & 0x1f00000000ffffULL;
    x = (x ^ (x >> 32)) & 0x1fffffULL;
    return x;
}

constexpr std::uint32_t zigzag(std::int32_t v) {
    return (static_cast<std::uint32_t>(v) << 1) ^ static_cast<std::uint32_t>(v >> 31);
}
constexpr std::int32_t unzigzag(std::uint32_t z) {
    return static_cast<std::int32_t>((z >> 1) ^ (0u - (z & 1u)));
}

using detail::dequantize_int;
using detail::quantize;

/// One coefficient as the u32 word that is shuffled (PROTOCOL.md §4.1 and §4.3).
template <common::Coefficient C, bool Quantized>
std::uint32_t to_word(C c, double step) {
    if constexpr (Quantized) {
        return zigzag(quantize(static_cast<double>(c), step));
    } else if constexpr (std::is_same_v<C, float>) {
        return std::bit_cast<std::uint32_t>(c);
    } else {
        return zigzag(c);
    }
}

template <common::Coefficient C, bool Quantized>
C from_word(std::uint32_t w, double step) {
    if constexpr (Quantized) {
        if constexpr (std::is_same_v<C, float>) {
            return static_cast<float>(static_cast<double>(unzigzag(w)) * step);
        } else {
            return dequantize_int(unzigzag(w), step);
        }
    } else if constexpr (std::is_same_v<C, float>) {
        return std::bit_cast<float>(w);
    } else {
        return unzigzag(w);
    }
}

/// Byte-plane shuffle: byte b of word j goes to out[b · n + j].
void shuffle(const std::uint32_t* words, std::size_t n, std::uint8_t* out) {
    for (int b = 0; b < 4; ++b) {
        std::uint8_t* plane = out + static_cast<std::size_t>(b) * n;
        const int shift = 8 * b;
        for (std::size_t j = 0; j < n; ++j) plane[j] = static_cast<std::uint8_t>(words[j] >> shift);
    }
}

/// The inverse of shuffle for word j.
inline std::uint32_t unshuffled_word(const std::uint8_t* planes, std::size_t n, std::size_t j) {
    return std::uint32_t(planes[j]) | std::uint32_t(planes[n + j]) << 8 |
           std::uint32_t(planes[2 * n + j]) << 16 | std::uint32_t(planes[3 * n + j]) << 24;
}

using detail::code_mask;
using detail::coordinate_limit;
using detail::level_shift;
using detail::refuse;

std::string position_text(const common::Position3& p) {
    // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "(" + std::string&&.
    std::string text = "(";
    text += std::to_string(p[0]);
    text += ", ";
    text += std::to_string(p[1]);
    text += ", ";
    text += std::to_string(p[2]);
    text += ')';
    return text;
}

// ---------------------------------------------------------------------------------------------
// zstd contexts, one per thread: creating one per call would cost more than compressing a
// small batch.

struct CctxFree {
    void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
};
struct DctxFree {
    void operator()(ZSTD_DCtx* c) const { ZSTD_freeDCtx(c); }
};

ZSTD_CCtx* thread_cctx() {
    thread_local std::unique_ptr<ZSTD_CCtx, CctxFree> cctx(ZSTD_createCCtx());
    FOVEA_CHECK(cctx != nullptr);
    return cctx.get();
}
ZSTD_DCtx* thread_dctx() {
    thread_local std::unique_ptr<ZSTD_DCtx, DctxFree> dctx(ZSTD_createDCtx());
    FOVEA_CHECK(dctx != nullptr);
    return dctx.get();
}

/// Per-thread scratch of the node-block encoder and decoder: reused across calls, so a batch
/// costs no allocation once a thread has seen its largest batch.
struct Scratch {
    detail::NodeOrder order;                          // (level << 60 | code, index)
    std::vector<std::uint64_t> packed, packed_spare;  // see radix_sort_order
    std::vector<std::uint32_t> words;
    std::vector<std::uint8_t> raw;
};
Scratch& scratch() {
    thread_local Scratch s;
    return s;
}

/// Coordinates of at most this many bits (every grid the volume limits allow: 16384 voxels a
/// side leave 8192 nodes a side) let level, code and index share one u64.
constexpr int packed_coordinate_bits = 14;

/// Sorts `order` by its first member, for coordinates of at most `bits` <= 14 bits, with an LSD
/// radix sort of 11-bit digits over u64 words (level << 3·bits | code) << 16 | index. Keys are
/// distinct, so the result is the order std::sort gives (the fallback in encode_node_block).
/// Why not std::sort: on a 65536-node batch it took 70 % of the encoder's time (about 290 MB/s
/// of coefficients in all); two to four O(n) passes make the encoder run at zstd's pace.
void radix_sort_order(detail::NodeOrder& order, int bits) {
    static_assert(max_batch_nodes <= (1u << 16));
    Scratch& s = scratch();
    const std::size_t n = order.size();
    const int code_bits = 3 * bits;
    s.packed.resize(n);
    s.packed_spare.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        const std::uint64_t level = order[i].first >> level_shift;
        const std::uint64_t code = order[i].first & code_mask;
        s.packed[i] = (level << code_bits | code) << 16 | order[i].second;
    }
    constexpr int digit_bits = 11;
    constexpr std::size_t buckets = std::size_t{1} << digit_bits;
    const int key_bits = code_bits + 4;
    std::uint64_t* from = s.packed.data();
    std::uint64_t* to = s.packed_spare.data();
    for (int shift = 16; shift < 16 + key_bits; shift += digit_bits) {
        std::size_t counts[buckets] = {};
        for (std::size_t i = 0; i < n; ++i) ++counts[(from[i] >> shift) & (buckets - 1)];
        std::size_t sum = 0;
        for (std::size_t& c : counts) {
            const std::size_t here = c;
            c = sum;
            sum += here;
        }
        for (std::size_t i = 0; i < n; ++i)
            to[counts[(from[i] >> shift) & (buckets - 1)]++] = from[i];
        std::swap(from, to);
    }
    const std::uint64_t low_code = (std::uint64_t{1} << code_bits) - 1;
    for (std::size_t i = 0; i < n; ++i) {
        const std::uint64_t k = from[i];
        order[i] = {(k >> (code_bits + 16)) << level_shift | ((k >> 16) & low_code),
                    static_cast<std::uint32_t>(k & 0xffff)};
    }
}

template <common::Coefficient C, bool Quantized>
void write_group_coefficients(std::span<const C> coefficients,
                              const std::pair<std::uint64_t, std::uint32_t>* group,
                              std::size_t count, double step, std::uint32_t* words,
                              std::uint8_t* out) {
    // Subband-major words: like coefficients of neighbouring nodes sit side by side.
    for (std::size_t i = 0; i < count; ++i) {
        const C* c = coefficients.data() + std::size_t{7} * group[i].second;
        for (std::size_t s = 0; s < 7; ++s)
            words[s * count + i] = to_word<C, Quantized>(c[s], step);
    }
    shuffle(words, 7 * count, out);
}

template <common::Coefficient C, bool Quantized>
void read_group_coefficients(const std::uint8_t* planes, std::size_t count, double step, C* out) {
    const std::size_t n = 7 * count;
    for (std::size_t s = 0; s < 7; ++s) {
        for (std::size_t i = 0; i < count; ++i) {
            out[7 * i + s] =
                from_word<C, Quantized>(unshuffled_word(planes, n, s * count + i), step);
        }
    }
}

}  // namespace

std::uint64_t morton_code(const common::Position3& p) {
    return spread3(static_cast<std::uint64_t>(p[0])) |
           spread3(static_cast<std::uint64_t>(p[1])) << 1 |
           spread3(static_cast<std::uint64_t>(p[2])) << 2;
}

common::Position3 morton_position(std::uint64_t code) {
    return {static_cast<std::int64_t>(compact3(code)),
            static_cast<std::int64_t>(compact3(code >> 1)),
            static_cast<std::int64_t>(compact3(code >> 2))};
}

std::vector<std::uint8_t> zstd_compress(std::span<const std::uint8_t> data, int level) {
    FOVEA_CHECK(level >= 1 && level <= 19);
    std::vector<std::uint8_t> out(ZSTD_compressBound(data.size()));
    const std::size_t n =
        ZSTD_compressCCtx(thread_cctx(), out.data(), out.size(), data.data(), data.size(), level);
    // With a bound-sized output and a valid level, zstd fails only on a bug or out of memory.
    FOVEA_CHECK(!ZSTD_isError(n));
    out.resize(n);
    return out;
}

DecodeStatus zstd_decompress(std::span<const std::uint8_t> data, std::size_t max_bytes,
                             std::vector<std::uint8_t>& out, std::string* why) {
    const unsigned long long size = ZSTD_getFrameContentSize(data.data(), data.size());
    if (size == ZSTD_CONTENTSIZE_ERROR) {
        return refuse(why, DecodeStatus::malformed, "zstd: not a zstd frame");
    }
    if (size == ZSTD_CONTENTSIZE_UNKNOWN) {
        return refuse(why, DecodeStatus::malformed, "zstd: the frame does not state its size");
    }
    if (size > max_bytes) {
        return refuse(why, DecodeStatus::too_large,
                      "zstd: the frame claims " + std::to_string(size) + " bytes, more than the " +
                          std::to_string(max_bytes) + " allowed");
    }
    const std::size_t frame_bytes = ZSTD_findFrameCompressedSize(data.data(), data.size());
    if (ZSTD_isError(frame_bytes)) {
        return refuse(why, DecodeStatus::malformed,
                      std::string("zstd: ") + ZSTD_getErrorName(frame_bytes));
    }
    if (frame_bytes != data.size()) {
        return refuse(
            why, DecodeStatus::malformed,
            "zstd: " + std::to_string(data.size() - frame_bytes) + " bytes after the frame");
    }
    out.resize(static_cast<std::size_t>(size));
    const std::size_t got =
        ZSTD_decompressDCtx(thread_dctx(), out.data(), out.size(), data.data(), data.size());
    if (ZSTD_isError(got)) {
        return refuse(why, DecodeStatus::malformed, std::string("zstd: ") + ZSTD_getErrorName(got));
    }
    if (got != size) {
        return refuse(why, DecodeStatus::malformed,
                      "zstd: the frame holds " + std::to_string(got) + " bytes, not the " +
                          std::to_string(size) + " it states");
    }
    return DecodeStatus::ok;
}

namespace detail {

DecodeStatus refuse(std::string* why, DecodeStatus status, std::string text) {
    if (why) *why = std::move(text);
    return status;
}

DecodeStatus check_block_request(std::uint32_t expected_count, double quantization_step,
                                 std::string* why) {
    if (expected_count > max_batch_nodes) {
        return refuse(why, DecodeStatus::too_large,
                      "node block: " + std::to_string(expected_count) + " nodes is over the " +
                          std::to_string(max_batch_nodes) + " limit");
    }
    if (!std::isfinite(quantization_step) || quantization_step < 0) {
        return refuse(why, DecodeStatus::malformed,
                      "node block: quantization step " + std::to_string(quantization_step) +
                          " is not a finite number >= 0");
    }
    return DecodeStatus::ok;
}

void sort_nodes(std::span<const common::NodeKey> keys, NodeOrder& order) {
    FOVEA_CHECK(keys.size() <= max_batch_nodes);
    const std::size_t n = keys.size();
    order.resize(n);
    std::int64_t widest = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const common::NodeKey& k = keys[i];
        FOVEA_CHECK(k.level >= 0 && k.level < 16);
        for (std::int64_t c : k.position) FOVEA_CHECK(c >= 0 && c < coordinate_limit);
        widest |= k.position[0] | k.position[1] | k.position[2];
        order[i] = {std::uint64_t(k.level) << level_shift | morton_code(k.position),
                    static_cast<std::uint32_t>(i)};
    }
    // A batch that is sorted already (the scheduler's order often is) skips the sort.
    if (std::is_sorted(order.begin(), order.end())) return;
    const int bits = static_cast<int>(std::bit_width(static_cast<std::uint64_t>(widest)));
    if (bits <= packed_coordinate_bits) {
        radix_sort_order(order, bits);
    } else {
        std::sort(order.begin(), order.end());
    }
}

std::size_t group_end(const NodeOrder& order, std::size_t g) {
    const std::uint64_t level = order[g].first >> level_shift;
    std::size_t e = g + 1;
    while (e < order.size() && (order[e].first >> level_shift) == level) ++e;
    return e;
}

std::uint8_t* write_group_index(std::uint8_t* p, const NodeOrder& order, std::size_t g,
                                std::size_t e) {
    *p++ = static_cast<std::uint8_t>(order[g].first >> level_shift);
    p += write_varint(p, e - g);
    std::uint64_t previous = 0;
    for (std::size_t i = g; i < e; ++i) {
        const std::uint64_t code = order[i].first & code_mask;
        FOVEA_CHECK(i == g || code != previous);  // no node twice in one block
        p += write_varint(p, code - previous);
        previous = code;
    }
    return p;
}

DecodeStatus read_group_index(ByteReader& r, const common::WaveletLayout& layout,
                              std::uint32_t expected_count, int& previous_level,
                              std::vector<common::NodeKey>& keys, std::size_t& count,
                              std::string* why) {
    const std::size_t total = keys.size();
    std::uint8_t level = 0;
    r.u8(level);
    const std::string where = "node block: level " + std::to_string(level);
    if (level >= layout.levels()) {
        return refuse(
            why, DecodeStatus::malformed,
            where + " is not below the grid's " + std::to_string(layout.levels()) + " levels");
    }
    if (level <= previous_level) {
        return refuse(
            why, DecodeStatus::malformed,
            where + " follows level " + std::to_string(previous_level) + " (levels must ascend)");
    }
    previous_level = level;
    std::uint64_t claimed = 0;
    if (!r.varint(claimed)) {
        return refuse(why, DecodeStatus::malformed, where + ": the node count is cut off");
    }
    if (claimed == 0) {
        return refuse(why, DecodeStatus::malformed, where + ": a group of 0 nodes");
    }
    if (claimed > expected_count - total) {
        return refuse(why, DecodeStatus::malformed,
                      where + ": the block holds more than the expected " +
                          std::to_string(expected_count) + " nodes");
    }
    // Every node takes at least one byte of delta: a count sizes nothing the bytes do not back.
    if (claimed > r.remaining()) {
        return refuse(why, DecodeStatus::malformed,
                      where + ": " + std::to_string(claimed) + " nodes claimed, " +
                          std::to_string(r.remaining()) + " bytes left");
    }
    count = static_cast<std::size_t>(claimed);
    keys.resize(total + count);
    const common::Dims3 grid = layout.nodes(level);
    std::uint64_t code = 0;
    for (std::size_t i = 0; i < count; ++i) {
        std::uint64_t delta = 0;
        if (!r.varint(delta)) {
            return refuse(why, DecodeStatus::malformed,
                          where + ": the position of node " + std::to_string(i) + " is cut off");
        }
        if (i > 0 && delta == 0) {
            return refuse(
                why, DecodeStatus::malformed,
                where + ": node " + position_text(morton_position(code)) + " appears twice");
        }
        constexpr std::uint64_t code_limit = std::uint64_t{1} << 63;
        if (delta >= code_limit - code) {
            return refuse(why, DecodeStatus::malformed,
                          where + ": node " + std::to_string(i) + " lies outside the grid");
        }
        code += delta;
        const common::Position3 p = morton_position(code);
        if (p[0] >= grid[0] || p[1] >= grid[1] || p[2] >= grid[2]) {
            return refuse(why, DecodeStatus::malformed,
                          where + ": node " + position_text(p) + " is outside the " +
                              std::to_string(grid[0]) + "x" + std::to_string(grid[1]) + "x" +
                              std::to_string(grid[2]) + " node grid");
        }
        keys[total + i] = common::NodeKey{level, p};
    }
    return DecodeStatus::ok;
}

}  // namespace detail

template <common::Coefficient C>
std::vector<std::uint8_t> encode_node_block(std::span<const common::NodeKey> keys,
                                            std::span<const C> coefficients,
                                            double quantization_step, int zstd_level) {
    FOVEA_CHECK(keys.size() <= max_batch_nodes);
    FOVEA_CHECK(coefficients.size() == 7 * keys.size());
    FOVEA_CHECK(std::isfinite(quantization_step) && quantization_step >= 0);
    const std::size_t n = keys.size();
    Scratch& s = scratch();

    // 1. Sort key: level in the top bits, the Morton code below, so one sort groups the levels
    // and orders each.
    detail::sort_nodes(keys, s.order);

    // 2. Level groups: header, position deltas, shuffled coefficient words.
    s.raw.resize(max_node_block_bytes(static_cast<std::uint32_t>(n)));
    s.words.resize(7 * n);
    std::uint8_t* p = s.raw.data();
    for (std::size_t g = 0; g < n;) {
        const std::size_t e = detail::group_end(s.order, g);
        const std::size_t count = e - g;
        p = detail::write_group_index(p, s.order, g, e);
        if (quantization_step > 0) {
            write_group_coefficients<C, true>(coefficients, &s.order[g], count, quantization_step,
                                              s.words.data(), p);
        } else {
            write_group_coefficients<C, false>(coefficients, &s.order[g], count, 0, s.words.data(),
                                               p);
        }
        p += 28 * count;
        g = e;
    }
    const auto raw_size = static_cast<std::size_t>(p - s.raw.data());
    return zstd_compress(std::span<const std::uint8_t>(s.raw.data(), raw_size), zstd_level);
}

template <common::Coefficient C>
DecodeStatus decode_node_block(std::span<const std::uint8_t> payload, std::uint32_t expected_count,
                               const common::WaveletLayout& layout, double quantization_step,
                               NodeBlock<C>& out, std::string* why) {
    if (const DecodeStatus asked =
            detail::check_block_request(expected_count, quantization_step, why);
        asked != DecodeStatus::ok) {
        return asked;
    }
    Scratch& s = scratch();
    const DecodeStatus unpacked =
        zstd_decompress(payload, max_node_block_bytes(expected_count), s.raw, why);
    if (unpacked != DecodeStatus::ok) return unpacked;

    // The outputs grow group by group, each by what the body really holds: a claimed count
    // sizes nothing before its bytes are there.
    out.keys.clear();
    out.coefficients.clear();
    ByteReader r(s.raw);
    int previous_level = -1;
    std::size_t total = 0;
    while (r.remaining() > 0) {
        std::size_t count = 0;
        const DecodeStatus indexed = detail::read_group_index(r, layout, expected_count,
                                                              previous_level, out.keys, count, why);
        if (indexed != DecodeStatus::ok) return indexed;
        const std::string where = "node block: level " + std::to_string(previous_level);
        std::span<const std::uint8_t> planes;
        if (!r.bytes(28 * count, planes)) {
            return refuse(why, DecodeStatus::malformed,
                          where + ": " + std::to_string(28 * count) +
                              " bytes of coefficients needed, " + std::to_string(r.remaining()) +
                              " left");
        }
        out.coefficients.resize(7 * (total + count));
        C* dest = out.coefficients.data() + 7 * total;
        if (quantization_step > 0) {
            read_group_coefficients<C, true>(planes.data(), count, quantization_step, dest);
        } else {
            read_group_coefficients<C, false>(planes.data(), count, 0, dest);
        }
        total += count;
    }
    if (total != expected_count) {
        return refuse(why, DecodeStatus::malformed,
                      "node block: holds " + std::to_string(total) + " nodes, expected " +
                          std::to_string(expected_count));
    }
    return DecodeStatus::ok;
}

template <common::Coefficient C>
std::vector<std::uint8_t> encode_coefficients(std::span<const C> values, int zstd_level) {
    FOVEA_CHECK(values.size() <= max_approximation_cells);
    Scratch& s = scratch();
    s.words.resize(values.size());
    for (std::size_t i = 0; i < values.size(); ++i) s.words[i] = to_word<C, false>(values[i], 0);
    s.raw.resize(4 * values.size());
    shuffle(s.words.data(), values.size(), s.raw.data());
    return zstd_compress(s.raw, zstd_level);
}

template <common::Coefficient C>
DecodeStatus decode_coefficients(std::span<const std::uint8_t> payload, std::size_t expected_count,
                                 std::vector<C>& out, std::string* why) {
    if (expected_count > max_approximation_cells) {
        return refuse(why, DecodeStatus::too_large,
                      "approximation: " + std::to_string(expected_count) + " cells is over the " +
                          std::to_string(max_approximation_cells) + " limit");
    }
    Scratch& s = scratch();
    const DecodeStatus unpacked = zstd_decompress(payload, 4 * expected_count, s.raw, why);
    if (unpacked != DecodeStatus::ok) return unpacked;
    if (s.raw.size() != 4 * expected_count) {
        return refuse(why, DecodeStatus::malformed,
                      "approximation: " + std::to_string(s.raw.size()) + " bytes, expected " +
                          std::to_string(4 * expected_count));
    }
    out.resize(expected_count);
    for (std::size_t i = 0; i < expected_count; ++i) {
        out[i] = from_word<C, false>(unshuffled_word(s.raw.data(), expected_count, i), 0);
    }
    return DecodeStatus::ok;
}

#define FOVEA_PROTO_INSTANTIATE(C)                                                            \
    template std::vector<std::uint8_t> encode_node_block<C>(std::span<const common::NodeKey>, \
                                                            std::span<const C>, double, int); \
    template DecodeStatus decode_node_block<C>(std::span<const std::uint8_t>, std::uint32_t,  \
                                               const common::WaveletLayout&, double,          \
                                               NodeBlock<C>&, std::string*);                  \
    template std::vector<std::uint8_t> encode_coefficients<C>(std::span<const C>, int);       \
    template DecodeStatus decode_coefficients<C>(std::span<const std::uint8_t>, std::size_t,  \
                                                 std::vector<C>&, std::string*);

FOVEA_PROTO_INSTANTIATE(std::int32_t)
FOVEA_PROTO_INSTANTIATE(float)
#undef FOVEA_PROTO_INSTANTIATE

}  // namespace fovea::proto
