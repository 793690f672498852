// The modelled node encoding (proto/node_stream_codec.hpp, PROTOCOL.md §4.6): a whole foveal
// stream round trips exactly through one encoder and one decoder, whatever the batch sizes;
// the lossy mode keeps its bound; a batch needs its predecessors; and every damaged batch is
// refused with the reason named, never decoded into something else.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <vector>

#include "common/foveal/fovea.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/volume/phantom.hpp"
#include "common/wavelet/wavelet_volume.hpp"
#include "proto/node_codec.hpp"
#include "proto/node_index.hpp"
#include "proto/node_stream_codec.hpp"

namespace fovea::proto {
namespace {

using Bytes = std::vector<std::uint8_t>;

struct Batch {
    std::vector<common::NodeKey> keys;
    std::vector<std::int32_t> coefficients;
};

/// A phantom's whole transform in foveal order, cut into batches of the given sizes in turn.
std::vector<Batch> foveal_batches(const common::WaveletVolume<std::int32_t>& wv,
                                  const std::vector<std::size_t>& sizes) {
    const common::Dims3 d = wv.layout().dims();
    common::FovealScheduler<3> scheduler(common::volume_level_grid(wv.layout()),
                                         common::fovea_from_voxel({d[0] / 3, d[1] / 2, d[2] / 2}));
    std::vector<Batch> batches;
    std::vector<common::ScheduledNode<3>> out;
    for (std::size_t i = 0; scheduler.next(out, sizes[i % sizes.size()]) > 0; ++i) {
        Batch b;
        for (const auto& n : out) {
            b.keys.push_back({n.level, n.position});
            const auto d7 = wv.node(b.keys.back());
            b.coefficients.insert(b.coefficients.end(), d7.begin(), d7.end());
        }
        batches.push_back(std::move(b));
        out.clear();
    }
    return batches;
}

const common::WaveletVolume<std::int32_t>& phantom_transform() {
    static const auto wv = common::WaveletVolume<std::int32_t>::forward(
        common::make_phantom(common::parse_phantom_spec("phantom:shepp-logan:48")));
    return wv;
}

template <class C>
std::map<std::uint64_t, std::vector<C>> by_key(std::span<const common::NodeKey> keys,
                                               std::span<const C> coefficients) {
    std::map<std::uint64_t, std::vector<C>> m;
    for (std::size_t i = 0; i < keys.size(); ++i) {
        m[common::pack_node_key(keys[i])] =
            std::vector<C>(coefficients.begin() + 7 * i, coefficients.begin() + 7 * i + 7);
    }
    return m;
}

TEST(NodeStreamCodec, WholeFovealStreamRoundTripsExactlyAtAnyBatchSize) {
    const auto& wv = phantom_transform();
    const auto batches = foveal_batches(wv, {1, 7, 300, 4096, 2, 3000});
    ASSERT_GT(batches.size(), 12u);
    NodeStreamEncoder encoder(wv.layout().levels());
    NodeStreamDecoder decoder;
    std::size_t nodes = 0;
    for (std::size_t i = 0; i < batches.size(); ++i) {
        const Batch& b = batches[i];
        const Bytes payload = encoder.encode<std::int32_t>(b.keys, b.coefficients);
        NodeBlock<std::int32_t> out;
        std::string why;
        ASSERT_EQ(decoder.decode<std::int32_t>(payload, b.keys.size(), wv.layout(), 0, out, &why),
                  DecodeStatus::ok)
            << "batch " << i << ": " << why;
        ASSERT_EQ(by_key<std::int32_t>(out.keys, out.coefficients),
                  by_key<std::int32_t>(b.keys, b.coefficients))
            << "batch " << i;
        nodes += out.keys.size();
    }
    const auto& layout = wv.layout();
    std::size_t visible = 0;
    for (int l = 0; l < layout.levels(); ++l) {
        const auto v = layout.visible_nodes(l);
        visible += static_cast<std::size_t>(v[0] * v[1] * v[2]);
    }
    EXPECT_EQ(nodes, visible);
}

TEST(NodeStreamCodec, SmallerThanPerBatchZstdBlocksOnAPhantom) {
    // The reason the encoding exists, checked as a byte count (deterministic): at a slow
    // link's batch size and at the default one.
    const auto& wv = phantom_transform();
    for (std::size_t size : {256u, 4096u}) {
        NodeStreamEncoder encoder(wv.layout().levels());
        std::size_t modelled = 0, zstd_blocks = 0;
        for (const Batch& b : foveal_batches(wv, {size})) {
            modelled += encoder.encode<std::int32_t>(b.keys, b.coefficients).size();
            zstd_blocks += encode_node_block<std::int32_t>(b.keys, b.coefficients).size();
        }
        EXPECT_LT(modelled, zstd_blocks * 0.8) << "batches of " << size;
    }
}

TEST(NodeStreamCodec, ExtremeWordsRoundTrip) {
    // Words the binarization treats at its edges: 0, ±1, ±2^k around every exponent, and the
    // int32 ends, in random nodes of a small grid.
    const common::WaveletLayout layout({64, 64, 64}, 3);
    std::vector<std::int32_t> values = {0, 1, -1, std::numeric_limits<std::int32_t>::max(),
                                        std::numeric_limits<std::int32_t>::min()};
    for (int k = 1; k < 31; ++k) {
        for (std::int64_t v : {(1ll << k) - 1, 1ll << k, (1ll << k) + 1}) {
            values.push_back(static_cast<std::int32_t>(v));
            values.push_back(static_cast<std::int32_t>(-v));
        }
    }
    std::mt19937 rng(7);
    std::vector<common::NodeKey> keys;
    for (int i = 0; i < 512; ++i) {
        keys.push_back({2, {i % 16, (i / 16) % 16, i / 256}});
    }
    std::vector<std::int32_t> coefficients(7 * keys.size());
    for (auto& c : coefficients) c = values[rng() % values.size()];
    NodeStreamEncoder encoder(layout.levels());
    NodeStreamDecoder decoder;
    for (int round = 0; round < 3; ++round) {  // the models carry over between batches
        std::shuffle(coefficients.begin(), coefficients.end(), rng);
        const Bytes payload = encoder.encode<std::int32_t>(keys, coefficients);
        NodeBlock<std::int32_t> out;
        std::string why;
        ASSERT_EQ(decoder.decode<std::int32_t>(payload, keys.size(), layout, 0, out, &why),
                  DecodeStatus::ok)
            << why;
        EXPECT_EQ(by_key<std::int32_t>(out.keys, out.coefficients),
                  by_key<std::int32_t>(keys, coefficients));
    }
}

TEST(NodeStreamCodec, QuantizedBatchesKeepTheirBound) {
    const auto& wv = phantom_transform();
    const auto batches = foveal_batches(wv, {1000});
    for (double step : {1.0, 2.5, 8.0}) {
        NodeStreamEncoder encoder(wv.layout().levels());
        NodeStreamDecoder decoder;
        for (const Batch& b : batches) {
            const Bytes payload = encoder.encode<std::int32_t>(b.keys, b.coefficients, step);
            NodeBlock<std::int32_t> out;
            ASSERT_EQ(decoder.decode<std::int32_t>(payload, b.keys.size(), wv.layout(), step, out),
                      DecodeStatus::ok);
            const auto want = by_key<std::int32_t>(b.keys, b.coefficients);
            const auto got = by_key<std::int32_t>(out.keys, out.coefficients);
            ASSERT_EQ(got.size(), want.size());
            for (const auto& [key, cs] : want) {
                // The level's step (PROTOCOL.md §4.6): Δ at the finest level, 2^1.5 smaller a
                // level up, at least 1 on integers.
                const int above = wv.layout().levels() - 1 - common::unpack_node_key(key).level;
                const double level_step = std::max(1.0, step / std::pow(2.0, 1.5 * above));
                for (int s = 0; s < 7; ++s) {
                    const double error = std::abs(double(got.at(key)[s]) - cs[s]);
                    ASSERT_LE(error, level_step / 2 + 0.5) << "step " << step;
                    if (step == 1.0) {
                        ASSERT_EQ(error, 0.0);
                    }
                }
            }
        }
    }
}

TEST(NodeStreamCodec, QuantizedFloatBatchesKeepTheirBound) {
    const common::WaveletLayout layout({32, 32, 32}, 2);
    std::vector<common::NodeKey> keys;
    for (int i = 0; i < 64; ++i) keys.push_back({1, {i % 8, (i / 8) % 8, 0}});  // the finest
    std::mt19937 rng(3);
    std::normal_distribution<float> noise(0, 40);
    std::vector<float> coefficients(7 * keys.size());
    for (auto& c : coefficients) c = noise(rng);
    const double step = 0.25;
    NodeStreamEncoder encoder(layout.levels());
    NodeStreamDecoder decoder;
    const Bytes payload = encoder.encode<float>(keys, coefficients, step);
    NodeBlock<float> out;
    ASSERT_EQ(decoder.decode<float>(payload, keys.size(), layout, step, out), DecodeStatus::ok);
    const auto want = by_key<float>(keys, coefficients);
    const auto got = by_key<float>(out.keys, out.coefficients);
    for (const auto& [key, cs] : want) {
        for (int s = 0; s < 7; ++s) {
            EXPECT_LE(std::abs(double(got.at(key)[s]) - cs[s]), step / 2 + 1e-5);
        }
    }
    // Lossless f32 words are IEEE bits: the modelled encoding does not carry them.
    std::string why;
    EXPECT_EQ(decoder.decode<float>(payload, keys.size(), layout, 0, out, &why),
              DecodeStatus::malformed);
    EXPECT_NE(why.find("f32"), std::string::npos) << why;
}

TEST(NodeStreamCodec, LevelStepsAreTheSpecsExactly) {
    // PROTOCOL.md §4.6: Δ at the finest level, Δ·2^(−3k/2) k levels up, at least 1 on integers.
    EXPECT_EQ(detail::level_step(8, 4, 5, true), 8.0);
    EXPECT_EQ(detail::level_step(8, 3, 5, true), 2 * 1.4142135623730951);
    EXPECT_EQ(detail::level_step(8, 2, 5, true), 1.0);
    EXPECT_EQ(detail::level_step(8, 0, 5, true), 1.0);
    EXPECT_EQ(detail::level_step(8, 2, 5, false), 1.0);
    EXPECT_EQ(detail::level_step(8, 1, 5, false), 0.25 * 1.4142135623730951);
    EXPECT_EQ(detail::level_step(8, 0, 5, false), 8.0 / 64);
    EXPECT_EQ(detail::level_step(0.5, 3, 4, true), 1.0);  // a step below 1 on integers is 1
}

TEST(NodeStreamCodec, ABatchNeedsItsPredecessorsAndResetStartsAStream) {
    const auto& wv = phantom_transform();
    const auto batches = foveal_batches(wv, {500});
    ASSERT_GE(batches.size(), 3u);
    NodeStreamEncoder encoder(wv.layout().levels());
    std::vector<Bytes> payloads;
    for (const Batch& b : batches) {
        payloads.push_back(encoder.encode<std::int32_t>(b.keys, b.coefficients));
    }
    // A fresh decoder given the second batch: its position stream has no frame header.
    NodeStreamDecoder fresh;
    NodeBlock<std::int32_t> out;
    std::string why;
    EXPECT_EQ(fresh.decode<std::int32_t>(payloads[1], batches[1].keys.size(), wv.layout(), 0, out,
                                         &why),
              DecodeStatus::malformed);
    EXPECT_NE(why.find("index stream"), std::string::npos) << why;
    // After reset the same decoder reads a stream from its start.
    fresh.reset();
    for (std::size_t i = 0; i < 3; ++i) {
        ASSERT_EQ(fresh.decode<std::int32_t>(payloads[i], batches[i].keys.size(), wv.layout(), 0,
                                             out, &why),
                  DecodeStatus::ok)
            << i << ": " << why;
        EXPECT_EQ(by_key<std::int32_t>(out.keys, out.coefficients),
                  by_key<std::int32_t>(batches[i].keys, batches[i].coefficients));
    }
}

/// Decodes batches [0, k) of a stream, then `damaged` in place of batch k.
DecodeStatus decode_damaged(const std::vector<Batch>& batches, const std::vector<Bytes>& payloads,
                            std::size_t k, const Bytes& damaged, std::uint32_t count,
                            std::string& why) {
    const auto& layout = phantom_transform().layout();
    NodeStreamDecoder decoder;
    NodeBlock<std::int32_t> out;
    for (std::size_t i = 0; i < k; ++i) {
        EXPECT_EQ(decoder.decode<std::int32_t>(payloads[i], batches[i].keys.size(), layout, 0, out),
                  DecodeStatus::ok);
    }
    return decoder.decode<std::int32_t>(damaged, count, layout, 0, out, &why);
}

TEST(NodeStreamCodec, DamagedBatchesAreRefusedWithTheReason) {
    const auto& wv = phantom_transform();
    const auto batches = foveal_batches(wv, {400});
    NodeStreamEncoder encoder(wv.layout().levels());
    std::vector<Bytes> payloads;
    for (const Batch& b : batches) {
        payloads.push_back(encoder.encode<std::int32_t>(b.keys, b.coefficients));
    }
    const std::size_t k = 2;
    const Bytes& good = payloads[k];
    const auto count = static_cast<std::uint32_t>(batches[k].keys.size());
    std::string why;

    // Every cut: refused, never decoded.
    for (std::size_t cut = 0; cut < good.size(); cut += std::max<std::size_t>(1, good.size() / 97)) {
        const Bytes shorter(good.begin(), good.begin() + cut);
        EXPECT_EQ(decode_damaged(batches, payloads, k, shorter, count, why),
                  DecodeStatus::malformed)
            << "cut at " << cut;
    }
    Bytes longer = good;
    longer.push_back(0);
    EXPECT_EQ(decode_damaged(batches, payloads, k, longer, count, why), DecodeStatus::malformed);
    EXPECT_NE(why.find("after the coefficients"), std::string::npos) << why;

    EXPECT_EQ(decode_damaged(batches, payloads, k, good, count + 1, why), DecodeStatus::malformed);
    EXPECT_NE(why.find("expected"), std::string::npos) << why;
    EXPECT_EQ(decode_damaged(batches, payloads, k, good, count - 1, why), DecodeStatus::malformed);

    EXPECT_EQ(decode_damaged(batches, payloads, k, good, 65537, why), DecodeStatus::too_large);

    // After a failure the stream is over: even the right block is refused, until reset().
    {
        NodeStreamDecoder decoder;
        NodeBlock<std::int32_t> out;
        for (std::size_t i = 0; i < k; ++i) {
            ASSERT_EQ(decoder.decode<std::int32_t>(payloads[i], batches[i].keys.size(),
                                                   wv.layout(), 0, out),
                      DecodeStatus::ok);
        }
        EXPECT_EQ(decoder.decode<std::int32_t>(longer, count, wv.layout(), 0, out),
                  DecodeStatus::malformed);
        EXPECT_EQ(decoder.decode<std::int32_t>(good, count, wv.layout(), 0, out, &why),
                  DecodeStatus::malformed);
        EXPECT_NE(why.find("an earlier block of this stream failed"), std::string::npos) << why;
        decoder.reset();
        EXPECT_EQ(decoder.decode<std::int32_t>(payloads[0], batches[0].keys.size(), wv.layout(),
                                               0, out),
                  DecodeStatus::ok);
    }

    // An index length past the payload.
    Bytes lying = {0xff, 0xff, 0x03};
    EXPECT_EQ(decode_damaged(batches, payloads, k, lying, count, why), DecodeStatus::malformed);
    EXPECT_NE(why.find("index of"), std::string::npos) << why;

    // Flipped bits anywhere: refused or decoded to the right count, never a crash (the checks
    // that make that so run under the sanitizers and the fuzzer too).
    std::mt19937 rng(11);
    for (int trial = 0; trial < 200; ++trial) {
        Bytes flipped = good;
        flipped[rng() % flipped.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
        NodeStreamDecoder decoder;
        NodeBlock<std::int32_t> out;
        for (std::size_t i = 0; i < k; ++i) {
            decoder.decode<std::int32_t>(payloads[i], batches[i].keys.size(), wv.layout(), 0, out);
        }
        if (decoder.decode<std::int32_t>(flipped, count, wv.layout(), 0, out) == DecodeStatus::ok) {
            EXPECT_EQ(out.keys.size(), count);
            EXPECT_EQ(out.coefficients.size(), 7u * count);
        }
    }
}

}  // namespace
}  // namespace fovea::proto
