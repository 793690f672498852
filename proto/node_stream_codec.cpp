#include "proto/node_stream_codec.hpp"

#include <zstd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <type_traits>

#include "common/util/errors.hpp"
#include "proto/byte_io.hpp"
#include "proto/node_index.hpp"
#include "proto/range_coder.hpp"

namespace fovea::proto {

// ---------------------------------------------------------------------------------------------
// Models (PROTOCOL.md §4.6.3)

namespace {

constexpr int level_classes = 4;      // the finest three levels apart, the coarser together
constexpr int magnitude_classes = 8;  // 0..6 by size, 7 = nothing to go by
constexpr int max_exponent = 32;
constexpr int index_window_log = 20;  // the position stream's zstd window: 1 MiB a side

/// Probabilities that depend on the full context: whether a coefficient is 0, and its size.
struct ContextModel {
    BitModel nonzero;
    std::array<BitModel, max_exponent - 1> exponent;  // "exponent > i + 1"
};

/// Probabilities shared by a subband at a level class: signs and the top mantissa bits.
struct BandModel {
    std::array<BitModel, 3> sign;  // neighbours' signs sum to 0, > 0, < 0
    std::array<std::array<BitModel, 2>, max_exponent + 1> mantissa;
};

/// Size class of a mean magnitude: 0, 1, 2, ≤ 4, ≤ 8, ≤ 16, more.
int magnitude_class(std::uint64_t mean) {
    if (mean <= 2) return static_cast<int>(mean);
    if (mean <= 4) return 3;
    if (mean <= 8) return 4;
    if (mean <= 16) return 5;
    return 6;
}

std::uint64_t magnitude(std::int64_t v) { return static_cast<std::uint64_t>(v < 0 ? -v : v); }

/// Morton code of the neighbour one step down `axis`, or none when the node is on the grid's
/// low face. A Morton code grows with each coordinate, so that neighbour always comes earlier.
bool lower_neighbour(std::uint64_t code, int axis, std::uint64_t& out) {
    constexpr std::uint64_t x_bits = 0x1249249249249249ULL;
    const std::uint64_t mask = x_bits << axis;
    const std::uint64_t along = code & mask;
    if (along == 0) return false;
    out = ((along - 1) & mask) | (code & ~mask);
    return true;
}

/// The context of subband s of a node (PROTOCOL.md §4.6.3): from the node's own earlier
/// subbands and from its lower neighbours present in the same group.
struct NodeContext {
    std::array<const std::int64_t*, 3> neighbours{};
    int neighbour_count = 0;
    int level_class = 0;
};

}  // namespace

struct CoefficientModels {
    std::array<ContextModel,
               common::details_per_node * level_classes * magnitude_classes * magnitude_classes>
        contexts;
    std::array<BandModel, common::details_per_node * level_classes> bands;
};

struct IndexStream {
    ZSTD_CCtx* cctx = nullptr;
    ZSTD_DCtx* dctx = nullptr;
    ~IndexStream() {
        ZSTD_freeCCtx(cctx);
        ZSTD_freeDCtx(dctx);
    }
};

namespace {

/// One coefficient through the binarization of §4.6.3. The encoder passes the value and gets
/// it back; the decoder passes anything and gets what the bits say. Coder::bit(model, bit) and
/// Coder::direct(value, count) return the bit / bits coded.
template <class Coder>
std::int64_t code_coefficient(Coder& coder, CoefficientModels& models, const NodeContext& node,
                              std::uint64_t own_sum, int s, std::int64_t value) {
    // Own class: the mean magnitude of the subbands already coded in this node.
    const int own_class =
        s == 0 ? magnitude_classes - 1
               : magnitude_class((own_sum + std::uint64_t(s) / 2) / std::uint64_t(s));
    int neighbour_class = magnitude_classes - 1;
    int sign_sum = 0;
    if (node.neighbour_count > 0) {
        std::uint64_t sum = 0;
        for (int k = 0; k < node.neighbour_count; ++k) {
            const std::int64_t v = node.neighbours[k][s];
            sum += magnitude(v);
            sign_sum += (v > 0) - (v < 0);
        }
        const auto n = static_cast<std::uint64_t>(node.neighbour_count);
        neighbour_class = magnitude_class((sum + n / 2) / n);
    }
    const int band = s * level_classes + node.level_class;
    ContextModel& cm =
        models
            .contexts[(band * magnitude_classes + own_class) * magnitude_classes + neighbour_class];
    BandModel& bm = models.bands[band];

    if (!coder.bit(cm.nonzero, value != 0)) return 0;
    const int sign_context = sign_sum == 0 ? 0 : (sign_sum > 0 ? 1 : 2);
    const bool negative = coder.bit(bm.sign[sign_context], value < 0);
    const std::uint64_t a = magnitude(value);  // the encoder's; 1 .. 2^31
    const int e = static_cast<int>(std::bit_width(a));
    int exponent = 1;
    while (exponent < max_exponent && coder.bit(cm.exponent[exponent - 1], e > exponent)) {
        ++exponent;
    }
    std::uint64_t m = 1;
    if (exponent >= 2) m = m << 1 | coder.bit(bm.mantissa[exponent][0], (a >> (exponent - 2)) & 1);
    if (exponent >= 3) m = m << 1 | coder.bit(bm.mantissa[exponent][1], (a >> (exponent - 3)) & 1);
    if (exponent >= 4) {
        const int rest = exponent - 3;
        m = m << rest | coder.direct(static_cast<std::uint32_t>(a & ((1ull << rest) - 1)), rest);
    }
    return negative ? -static_cast<std::int64_t>(m) : static_cast<std::int64_t>(m);
}

struct EncodingCoder {
    RangeEncoder& rc;
    int bit(BitModel& m, bool b) {
        rc.bit(m, b);
        return b;
    }
    std::uint32_t direct(std::uint32_t v, int n) {
        rc.direct_bits(v, n);
        return v;
    }
};

struct DecodingCoder {
    RangeDecoder& rc;
    int bit(BitModel& m, bool) { return rc.bit(m); }
    std::uint32_t direct(std::uint32_t, int n) { return rc.direct_bits(n); }
};

/// Index of `wanted` among codes[0, end) (ascending), or `end`. Searches back from the end
/// in growing steps first: a lower neighbour is mostly a few nodes behind.
std::size_t find_before(const std::uint64_t* codes, std::size_t end, std::uint64_t wanted) {
    std::size_t hi = end, step = 1;
    while (hi > 0 && codes[hi - 1] > wanted) {
        const std::size_t lo = hi > step ? hi - step : 0;
        if (codes[lo] <= wanted) {
            hi = static_cast<std::size_t>(std::upper_bound(codes + lo, codes + hi, wanted) - codes);
            break;
        }
        hi = lo;
        step *= 2;
    }
    return hi > 0 && codes[hi - 1] == wanted ? hi - 1 : end;
}

/// Codes one level group's words (node-major, 7 a node, in the group's Morton order) through
/// the models; the decoder's words are written as they come, so neighbours are ready.
template <class Coder>
void code_group(Coder& coder, CoefficientModels& models, const std::uint64_t* codes,
                std::size_t count, int level_class, std::int64_t* words) {
    for (std::size_t i = 0; i < count; ++i) {
        NodeContext node;
        node.level_class = level_class;
        for (int axis = 0; axis < 3; ++axis) {
            std::uint64_t wanted = 0;
            if (!lower_neighbour(codes[i], axis, wanted)) continue;
            const std::size_t at = find_before(codes, i, wanted);
            if (at != i) node.neighbours[node.neighbour_count++] = words + 7 * at;
        }
        std::int64_t* own = words + 7 * i;
        std::uint64_t own_sum = 0;
        for (int s = 0; s < 7; ++s) {
            own[s] = code_coefficient(coder, models, node, own_sum, s, own[s]);
            own_sum += magnitude(own[s]);
        }
    }
}

int level_class_of(int level, int levels) {
    return std::min(levels - 1 - level, level_classes - 1);
}

/// Per-thread scratch (a batch costs no allocation once a thread has seen its largest).
struct StreamScratch {
    detail::NodeOrder order;
    std::vector<std::uint8_t> index;
    std::vector<std::uint64_t> codes;
    std::vector<std::int64_t> words;
    std::vector<std::size_t> group_starts;
};
StreamScratch& stream_scratch() {
    thread_local StreamScratch s;
    return s;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Encoder

NodeStreamEncoder::NodeStreamEncoder(int levels, int zstd_level)
    : m_levels(levels),
      m_models(std::make_unique<CoefficientModels>()),
      m_index(std::make_unique<IndexStream>()) {
    FOVEA_CHECK(levels >= 1 && levels <= common::max_levels);
    FOVEA_CHECK(zstd_level >= 1 && zstd_level <= 19);
    m_index->cctx = ZSTD_createCCtx();
    FOVEA_CHECK(m_index->cctx != nullptr);
    FOVEA_CHECK(
        !ZSTD_isError(ZSTD_CCtx_setParameter(m_index->cctx, ZSTD_c_compressionLevel, zstd_level)));
    FOVEA_CHECK(
        !ZSTD_isError(ZSTD_CCtx_setParameter(m_index->cctx, ZSTD_c_windowLog, index_window_log)));
}

NodeStreamEncoder::~NodeStreamEncoder() = default;
NodeStreamEncoder::NodeStreamEncoder(NodeStreamEncoder&&) noexcept = default;
NodeStreamEncoder& NodeStreamEncoder::operator=(NodeStreamEncoder&&) noexcept = default;

template <common::Coefficient C>
std::vector<std::uint8_t> NodeStreamEncoder::encode(std::span<const common::NodeKey> keys,
                                                    std::span<const C> coefficients,
                                                    double quantization_step) {
    FOVEA_CHECK(coefficients.size() == 7 * keys.size());
    FOVEA_CHECK(std::isfinite(quantization_step) && quantization_step >= 0);
    FOVEA_CHECK((std::is_same_v<C, std::int32_t> || quantization_step > 0));
    StreamScratch& s = stream_scratch();
    detail::sort_nodes(keys, s.order);
    const std::size_t n = s.order.size();
    for (const auto& entry : s.order) {
        FOVEA_CHECK(static_cast<int>(entry.first >> detail::level_shift) < m_levels);
    }

    // 1. The index, through the stream's zstd stream, flushed so this batch decodes alone.
    s.index.resize(max_node_block_bytes(static_cast<std::uint32_t>(n)));
    std::uint8_t* p = s.index.data();
    for (std::size_t g = 0; g < n;) {
        const std::size_t e = detail::group_end(s.order, g);
        p = detail::write_group_index(p, s.order, g, e);
        g = e;
    }
    const auto index_size = static_cast<std::size_t>(p - s.index.data());
    std::vector<std::uint8_t> zipped(ZSTD_compressBound(index_size) + 64);
    ZSTD_inBuffer in{s.index.data(), index_size, 0};
    ZSTD_outBuffer out{zipped.data(), zipped.size(), 0};
    for (;;) {
        const std::size_t left = ZSTD_compressStream2(m_index->cctx, &out, &in, ZSTD_e_flush);
        FOVEA_CHECK(!ZSTD_isError(left));
        if (left == 0) break;
        zipped.resize(zipped.size() * 2);  // rare: the bound plus slack did not hold the flush
        out.dst = zipped.data();
        out.size = zipped.size();
    }
    std::vector<std::uint8_t> payload;
    payload.reserve(10 + out.pos + 4 * n + 16);
    append_varint(payload, out.pos);
    payload.insert(payload.end(), zipped.begin(), zipped.begin() + out.pos);

    // 2. The coefficients, range coded group by group.
    s.codes.resize(n);
    s.words.resize(7 * n);
    constexpr bool integer_words = std::is_same_v<C, std::int32_t>;
    for (std::size_t i = 0; i < n; ++i) {
        s.codes[i] = s.order[i].first & detail::code_mask;
        const C* c = coefficients.data() + std::size_t{7} * s.order[i].second;
        const int level = static_cast<int>(s.order[i].first >> detail::level_shift);
        const double step = quantization_step > 0 ? detail::level_step(quantization_step, level,
                                                                       m_levels, integer_words)
                                                  : 0;
        for (int b = 0; b < 7; ++b) {
            if (quantization_step > 0) {
                s.words[7 * i + b] = detail::quantize(static_cast<double>(c[b]), step);
            } else {
                s.words[7 * i + b] = static_cast<std::int64_t>(c[b]);
            }
        }
    }
    RangeEncoder rc(payload);
    EncodingCoder coder{rc};
    for (std::size_t g = 0; g < n;) {
        const std::size_t e = detail::group_end(s.order, g);
        const int level = static_cast<int>(s.order[g].first >> detail::level_shift);
        code_group(coder, *m_models, s.codes.data() + g, e - g, level_class_of(level, m_levels),
                   s.words.data() + 7 * g);
        g = e;
    }
    rc.finish();
    return payload;
}

// ---------------------------------------------------------------------------------------------
// Decoder

NodeStreamDecoder::NodeStreamDecoder() { reset(); }
NodeStreamDecoder::~NodeStreamDecoder() = default;
NodeStreamDecoder::NodeStreamDecoder(NodeStreamDecoder&&) noexcept = default;
NodeStreamDecoder& NodeStreamDecoder::operator=(NodeStreamDecoder&&) noexcept = default;

void NodeStreamDecoder::reset() {
    m_broken = false;
    // Reuses what it allocated: a client opens many streams, a fuzzer millions.
    if (!m_models) {
        m_models = std::make_unique<CoefficientModels>();
    } else {
        *m_models = CoefficientModels{};
    }
    if (!m_index) {
        m_index = std::make_unique<IndexStream>();
        m_index->dctx = ZSTD_createDCtx();
        FOVEA_CHECK(m_index->dctx != nullptr);
        // A hostile stream cannot make the client hold a larger window than the encoder uses.
        FOVEA_CHECK(!ZSTD_isError(
            ZSTD_DCtx_setParameter(m_index->dctx, ZSTD_d_windowLogMax, index_window_log)));
    } else {
        FOVEA_CHECK(!ZSTD_isError(ZSTD_DCtx_reset(m_index->dctx, ZSTD_reset_session_only)));
    }
}

template <common::Coefficient C>
DecodeStatus NodeStreamDecoder::decode(std::span<const std::uint8_t> payload,
                                       std::uint32_t expected_count,
                                       const common::WaveletLayout& layout,
                                       double quantization_step, NodeBlock<C>& out,
                                       std::string* why) {
    // Every refusal below leaves the state past a block that did not decode: the stream
    // cannot go on (PROTOCOL.md §4.6), so this one is the last until reset().
    const DecodeStatus status =
        decode_block(payload, expected_count, layout, quantization_step, out, why);
    if (status != DecodeStatus::ok) m_broken = true;
    return status;
}

template <common::Coefficient C>
DecodeStatus NodeStreamDecoder::decode_block(std::span<const std::uint8_t> payload,
                                             std::uint32_t expected_count,
                                             const common::WaveletLayout& layout,
                                             double quantization_step, NodeBlock<C>& out,
                                             std::string* why) {
    using detail::refuse;
    if (m_broken) {
        return refuse(why, DecodeStatus::malformed,
                      "node block: an earlier block of this stream failed to decode, so no later "
                      "one can (a new Opened starts a new stream)");
    }
    if (const DecodeStatus asked =
            detail::check_block_request(expected_count, quantization_step, why);
        asked != DecodeStatus::ok) {
        return asked;
    }
    if (std::is_same_v<C, float> && quantization_step == 0) {
        return refuse(why, DecodeStatus::malformed,
                      "node block: a lossless modelled batch in an f32 stream (its words are "
                      "IEEE bits; only encoding 0 carries them)");
    }
    out.keys.clear();
    out.coefficients.clear();

    // 1. The index.
    ByteReader r(payload);
    std::uint64_t zipped_size = 0;
    if (!r.varint(zipped_size)) {
        return refuse(why, DecodeStatus::malformed, "node block: the index length is cut off");
    }
    std::span<const std::uint8_t> zipped;
    if (!r.bytes(zipped_size, zipped)) {
        return refuse(why, DecodeStatus::malformed,
                      "node block: an index of " + std::to_string(zipped_size) + " bytes, " +
                          std::to_string(r.remaining()) + " left");
    }
    StreamScratch& s = stream_scratch();
    // The index of N nodes: at most 10 bytes of delta a node and 11 a group header, 16 groups.
    const std::size_t bound = 10 * std::size_t{expected_count} + 16 * 11;
    s.index.resize(bound + 1);
    ZSTD_inBuffer in{zipped.data(), zipped.size(), 0};
    ZSTD_outBuffer unzipped{s.index.data(), s.index.size(), 0};
    do {
        const std::size_t ret = ZSTD_decompressStream(m_index->dctx, &unzipped, &in);
        if (ZSTD_isError(ret)) {
            return refuse(why, DecodeStatus::malformed,
                          std::string("node block: the index stream: ") + ZSTD_getErrorName(ret));
        }
        if (unzipped.pos > bound) {
            return refuse(why, DecodeStatus::malformed,
                          "node block: the index is longer than " + std::to_string(expected_count) +
                              " nodes can take");
        }
    } while (in.pos < in.size);
    ByteReader index(std::span<const std::uint8_t>(s.index.data(), unzipped.pos));
    int previous_level = -1;
    std::vector<std::size_t>& group_starts = s.group_starts;
    group_starts.clear();
    while (index.remaining() > 0) {
        std::size_t count = 0;
        group_starts.push_back(out.keys.size());
        const DecodeStatus indexed = detail::read_group_index(index, layout, expected_count,
                                                              previous_level, out.keys, count, why);
        if (indexed != DecodeStatus::ok) return indexed;
    }
    const std::size_t n = out.keys.size();
    if (n != expected_count) {
        return refuse(why, DecodeStatus::malformed,
                      "node block: the index holds " + std::to_string(n) + " nodes, expected " +
                          std::to_string(expected_count));
    }
    group_starts.push_back(n);

    // 2. The coefficients. The index proved n nodes exist, so 7n words are backed by bytes.
    s.codes.resize(n);
    for (std::size_t i = 0; i < n; ++i) s.codes[i] = morton_code(out.keys[i].position);
    s.words.assign(7 * n, 0);
    const std::span<const std::uint8_t> coded = payload.subspan(r.offset());
    RangeDecoder rc(coded);
    if (!rc.well_formed()) {
        return refuse(why, DecodeStatus::malformed,
                      "node block: the coefficients are not range-coded data");
    }
    DecodingCoder coder{rc};
    for (std::size_t g = 0; g + 1 < group_starts.size(); ++g) {
        const std::size_t b = group_starts[g], e = group_starts[g + 1];
        code_group(coder, *m_models, s.codes.data() + b, e - b,
                   level_class_of(out.keys[b].level, layout.levels()), s.words.data() + 7 * b);
        if (rc.overrun()) break;
    }
    if (rc.overrun()) {
        return refuse(why, DecodeStatus::malformed,
                      "node block: the coefficients are cut off (" + std::to_string(coded.size()) +
                          " bytes)");
    }
    if (rc.consumed() != coded.size()) {
        return refuse(why, DecodeStatus::malformed,
                      "node block: " + std::to_string(coded.size() - rc.consumed()) +
                          " bytes after the coefficients");
    }
    out.coefficients.resize(7 * n);
    constexpr bool integer_words = std::is_same_v<C, std::int32_t>;
    double step = 0;
    for (std::size_t i = 0; i < 7 * n; ++i) {
        if (i % 7 == 0 && quantization_step > 0) {
            step = detail::level_step(quantization_step, out.keys[i / 7].level, layout.levels(),
                                      integer_words);
        }
        const std::int64_t w = s.words[i];
        if (w > std::numeric_limits<std::int32_t>::max() ||
            w < std::numeric_limits<std::int32_t>::min()) {
            return refuse(why, DecodeStatus::malformed,
                          "node block: coefficient " + std::to_string(i % 7) + " of node " +
                              std::to_string(i / 7) + " does not fit 32 bits");
        }
        const auto q = static_cast<std::int32_t>(w);
        if (quantization_step > 0) {
            if constexpr (std::is_same_v<C, float>) {
                out.coefficients[i] = static_cast<float>(double(q) * step);
            } else {
                out.coefficients[i] = detail::dequantize_int(q, step);
            }
        } else {
            out.coefficients[i] = static_cast<C>(q);
        }
    }
    return DecodeStatus::ok;
}

template std::vector<std::uint8_t> NodeStreamEncoder::encode<std::int32_t>(
    std::span<const common::NodeKey>, std::span<const std::int32_t>, double);
template std::vector<std::uint8_t> NodeStreamEncoder::encode<float>(
    std::span<const common::NodeKey>, std::span<const float>, double);
template DecodeStatus NodeStreamDecoder::decode<std::int32_t>(std::span<const std::uint8_t>,
                                                              std::uint32_t,
                                                              const common::WaveletLayout&, double,
                                                              NodeBlock<std::int32_t>&,
                                                              std::string*);
template DecodeStatus NodeStreamDecoder::decode<float>(std::span<const std::uint8_t>, std::uint32_t,
                                                       const common::WaveletLayout&, double,
                                                       NodeBlock<float>&, std::string*);
template DecodeStatus NodeStreamDecoder::decode_block<std::int32_t>(
    std::span<const std::uint8_t>, std::uint32_t, const common::WaveletLayout&, double,
    NodeBlock<std::int32_t>&, std::string*);
template DecodeStatus NodeStreamDecoder::decode_block<float>(std::span<const std::uint8_t>,
                                                             std::uint32_t,
                                                             const common::WaveletLayout&, double,
                                                             NodeBlock<float>&, std::string*);

}  // namespace fovea::proto
