#pragma once
// The modelled node encoding (PROTOCOL.md §4.6, protocol version 2): NodeBatch encodings 2
// (lossless) and 3 (quantized) for streams whose words are integers.
//
// What it buys: the complete lossless stream of an 8-bit MRI comes out smaller than zstd −19
// of the raw volume (docs/performance.md, "Bytes"), where the per-batch zstd block of §4.1 is 25–30 % larger.
// Two things make the difference, both measured (tests/bench/bench_bytes.cpp):
//
//   - the coefficients are range coded bit by bit with adaptive probabilities, in contexts
//     taken from the same node's earlier subbands and from its neighbours in the batch;
//   - the state — those probabilities, and the zstd stream the node positions travel in —
//     lives as long as the stream, not one batch: small batches (a slow link's) no longer pay
//     for learning the statistics again, and positions find their repeats in earlier batches.
//
// So a batch decodes only after every earlier batch of its stream, in order, which is how a
// stream and a recording arrive anyway; Opened starts a new stream and calls for reset().
// Every prefix of the stream stays renderable.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/wavelet/node_set.hpp"
#include "common/wavelet/wavelet_layout.hpp"
#include "proto/node_codec.hpp"
#include "proto/wire.hpp"

namespace fovea::proto {

struct CoefficientModels;
struct IndexStream;

/// The server's side of one stream. Thread safety: one thread at a time.
class NodeStreamEncoder {
  public:
    /// `levels` = the layout's L (contexts tell the finest levels apart); zstd_level 1..19 for
    /// the position stream.
    explicit NodeStreamEncoder(int levels, int zstd_level = 1);
    ~NodeStreamEncoder();
    NodeStreamEncoder(NodeStreamEncoder&&) noexcept;
    NodeStreamEncoder& operator=(NodeStreamEncoder&&) noexcept;

    /// Encodes the next batch of the stream. Keys and coefficients as encode_node_block (the
    /// same checks); quantization_step 0 = lossless, which only an int32 stream may ask for
    /// (an f32 stream's lossless words are IEEE bits: it uses §4.1); > 0 = the finest level's
    /// step, coarser levels finer (detail::level_step, PROTOCOL.md §4.6).
    template <common::Coefficient C>
    std::vector<std::uint8_t> encode(std::span<const common::NodeKey> keys,
                                     std::span<const C> coefficients,
                                     double quantization_step = 0);

  private:
    int m_levels;
    std::unique_ptr<CoefficientModels> m_models;
    std::unique_ptr<IndexStream> m_index;
};

/// The client's side of one stream. After a failure the stream cannot go on (its state is
/// past the failed batch); reset() starts a new one. Thread safety: one thread at a time.
class NodeStreamDecoder {
  public:
    NodeStreamDecoder();
    ~NodeStreamDecoder();
    NodeStreamDecoder(NodeStreamDecoder&&) noexcept;
    NodeStreamDecoder& operator=(NodeStreamDecoder&&) noexcept;

    /// Forgets the stream: the next batch must be a stream's first.
    void reset();

    /// Decodes the stream's next batch, which must hold exactly expected_count nodes inside
    /// the layout's node grids, none twice. quantization_step 0 = lossless (int32 only), > 0 =
    /// the step. Keys come out per level ascending, each level in Morton order. Never
    /// allocates more than the count allows.
    template <common::Coefficient C>
    DecodeStatus decode(std::span<const std::uint8_t> payload, std::uint32_t expected_count,
                        const common::WaveletLayout& layout, double quantization_step,
                        NodeBlock<C>& out, std::string* why = nullptr);

  private:
    template <common::Coefficient C>
    DecodeStatus decode_block(std::span<const std::uint8_t> payload, std::uint32_t expected_count,
                              const common::WaveletLayout& layout, double quantization_step,
                              NodeBlock<C>& out, std::string* why);

    std::unique_ptr<CoefficientModels> m_models;
    std::unique_ptr<IndexStream> m_index;
    bool m_broken = false;  // a block failed: nothing more decodes until reset()
};

}  // namespace fovea::proto
