// The coefficient codec (proto/node_codec.hpp, PROTOCOL.md §4): node blocks and the
// approximation round trip exactly, the lossy mode keeps its error bound, and every kind of
// damaged block is refused with the reason named.

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <vector>

#include "proto/byte_io.hpp"
#include "proto/node_codec.hpp"

namespace fovea::proto {
namespace {

using Bytes = std::vector<std::uint8_t>;

/// The scalar definition of PROTOCOL.md §4.1, bit by bit: the reference for morton_code.
std::uint64_t reference_morton(const common::Position3& p) {
    std::uint64_t code = 0;
    for (int i = 0; i < 21; ++i) {
        for (int axis = 0; axis < 3; ++axis) {
            code |= std::uint64_t((p[axis] >> i) & 1) << (3 * i + axis);
        }
    }
    return code;
}

/// Distinct random nodes of every level of `layout`, in random order.
std::vector<common::NodeKey> random_nodes(const common::WaveletLayout& layout,
                                          std::size_t per_level, std::mt19937& rng) {
    std::vector<common::NodeKey> keys;
    for (int level = 0; level < layout.levels(); ++level) {
        const common::Dims3 n = layout.nodes(level);
        const auto cells = static_cast<std::size_t>(n[0] * n[1] * n[2]);
        std::set<std::int64_t> picked;
        while (picked.size() < std::min(per_level, cells)) picked.insert(rng() % cells);
        for (std::int64_t i : picked) {
            keys.push_back({level, {i % n[0], (i / n[0]) % n[1], i / (n[0] * n[1])}});
        }
    }
    std::shuffle(keys.begin(), keys.end(), rng);
    return keys;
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

/// Compresses hand-written raw block bytes and decodes them; returns the status and `why`.
DecodeStatus decode_raw(const Bytes& raw, std::uint32_t expected, const common::WaveletLayout& l,
                        std::string& why) {
    NodeBlock<std::int32_t> out;
    return decode_node_block<std::int32_t>(zstd_compress(raw, 1), expected, l, 0, out, &why);
}

/// A raw level group: level, count, the given deltas, then zeroed coefficients.
void append_group(Bytes& raw, std::uint8_t level, const std::vector<std::uint64_t>& deltas) {
    raw.push_back(level);
    append_varint(raw, deltas.size());
    for (std::uint64_t d : deltas) append_varint(raw, d);
    raw.resize(raw.size() + 28 * deltas.size(), 0);
}

// Padded 56x40x40: node grids 7x5x5, 14x10x10 and 28x20x20.
const common::WaveletLayout small_layout({50, 40, 33}, 3);

TEST(Morton, MatchesTheBitByBitDefinitionAndInverts) {
    std::mt19937 rng(7);
    for (int i = 0; i < 10000; ++i) {
        const auto c = [&] { return static_cast<std::int64_t>(rng() % (1u << 21)); };
        const common::Position3 p{c(), c(), c()};
        const std::uint64_t code = morton_code(p);
        ASSERT_EQ(code, reference_morton(p));
        ASSERT_EQ(morton_position(code), p);
    }
    EXPECT_EQ(morton_code({1, 0, 0}), 1u);
    EXPECT_EQ(morton_code({0, 1, 0}), 2u);
    EXPECT_EQ(morton_code({0, 0, 1}), 4u);
    EXPECT_EQ(morton_code({3, 0, 0}), 9u);
}

TEST(NodeBlock, RoundTripsInt32NodesOfSeveralLevelsGivenInAnyOrder) {
    std::mt19937 rng(1);
    const common::WaveletLayout layout({100, 90, 70}, 4);
    const auto keys = random_nodes(layout, 3000, rng);
    std::vector<std::int32_t> coefficients(7 * keys.size());
    for (auto& c : coefficients) c = static_cast<std::int32_t>(rng());
    coefficients[0] = std::numeric_limits<std::int32_t>::min();
    coefficients[1] = std::numeric_limits<std::int32_t>::max();

    const Bytes payload = encode_node_block<std::int32_t>(keys, coefficients);
    NodeBlock<std::int32_t> out;
    std::string why;
    ASSERT_EQ(decode_node_block<std::int32_t>(payload, keys.size(), layout, 0, out, &why),
              DecodeStatus::ok)
        << why;
    ASSERT_EQ(out.keys.size(), keys.size());
    EXPECT_EQ((by_key<std::int32_t>(out.keys, out.coefficients)),
              (by_key<std::int32_t>(keys, coefficients)));
    // Block order: levels ascending, each in Morton order.
    for (std::size_t i = 1; i < out.keys.size(); ++i) {
        const auto& a = out.keys[i - 1];
        const auto& b = out.keys[i];
        ASSERT_TRUE(a.level < b.level ||
                    (a.level == b.level && morton_code(a.position) < morton_code(b.position)));
    }
}

TEST(NodeBlock, RoundTripsFloatBitsExactly) {
    std::mt19937 rng(2);
    const auto keys = random_nodes(small_layout, 500, rng);
    std::vector<float> coefficients(7 * keys.size());
    std::uniform_real_distribution<float> u(-1e6f, 1e6f);
    for (auto& c : coefficients) c = u(rng);
    const float specials[] = {-0.0f,
                              0.0f,
                              std::numeric_limits<float>::denorm_min(),
                              -std::numeric_limits<float>::max(),
                              std::numeric_limits<float>::infinity(),
                              std::numeric_limits<float>::quiet_NaN()};
    std::copy(std::begin(specials), std::end(specials), coefficients.begin());

    const Bytes payload = encode_node_block<float>(keys, coefficients);
    NodeBlock<float> out;
    std::string why;
    ASSERT_EQ(decode_node_block<float>(payload, keys.size(), small_layout, 0, out, &why),
              DecodeStatus::ok)
        << why;
    auto bits = [](std::span<const common::NodeKey> k, std::span<const float> c) {
        std::vector<std::uint32_t> b(c.size());
        for (std::size_t i = 0; i < c.size(); ++i) b[i] = std::bit_cast<std::uint32_t>(c[i]);
        return by_key<std::uint32_t>(k, b);
    };
    EXPECT_EQ(bits(out.keys, out.coefficients), bits(keys, coefficients));
}

TEST(NodeBlock, EncodingDoesNotDependOnTheInputOrder) {
    std::mt19937 rng(8);
    const common::WaveletLayout layout({100, 90, 70}, 4);
    auto keys = random_nodes(layout, 2000, rng);
    std::vector<std::int32_t> coefficients(7 * keys.size());
    for (std::size_t i = 0; i < coefficients.size(); ++i) coefficients[i] = int(i % 97) - 48;
    const Bytes first = encode_node_block<std::int32_t>(keys, coefficients);
    // The same nodes with their coefficients, reversed.
    std::reverse(keys.begin(), keys.end());
    std::vector<std::int32_t> reversed(coefficients.size());
    for (std::size_t i = 0; i < keys.size(); ++i) {
        std::copy_n(coefficients.begin() + 7 * (keys.size() - 1 - i), 7, reversed.begin() + 7 * i);
    }
    EXPECT_EQ(encode_node_block<std::int32_t>(keys, reversed), first);
}

TEST(NodeBlock, SortsCoordinatesWiderThanAnyGridToo) {
    // Coordinates above 2^14 take the encoder's std::sort path; the block is still in order.
    const std::vector<common::NodeKey> keys{
        {0, {1 << 19, 0, 0}}, {0, {1, 0, 0}}, {0, {1 << 15, 3, 0}}, {0, {0, 0, 0}}};
    const std::vector<std::int32_t> coefficients(28, 1);
    Bytes raw;
    ASSERT_EQ(zstd_decompress(encode_node_block<std::int32_t>(keys, coefficients), 1 << 16, raw),
              DecodeStatus::ok);
    ByteReader r(raw);
    std::uint8_t level = 9;
    std::uint64_t count = 0;
    ASSERT_TRUE(r.u8(level) && r.varint(count));
    EXPECT_EQ(level, 0);
    ASSERT_EQ(count, 4u);
    std::vector<std::uint64_t> codes;
    std::uint64_t code = 0;
    for (int i = 0; i < 4; ++i) {
        std::uint64_t delta = 0;
        ASSERT_TRUE(r.varint(delta));
        codes.push_back(code += delta);
    }
    EXPECT_EQ(codes,
              (std::vector<std::uint64_t>{0, morton_code({1, 0, 0}), morton_code({1 << 15, 3, 0}),
                                          morton_code({1 << 19, 0, 0})}));
    EXPECT_EQ(r.remaining(), 4u * 28);
}

TEST(NodeBlock, MatchesTheWorkedExampleOfProtocolMd) {
    // PROTOCOL.md §4.1: level 1, nodes (1, 0, 0) and (0, 1, 0), subband 0 of the second = -1.
    const std::vector<common::NodeKey> keys{{1, {0, 1, 0}}, {1, {1, 0, 0}}};
    std::vector<std::int32_t> coefficients(14, 0);
    coefficients[0] = -1;  // keys[0] is (0, 1, 0)
    Bytes raw;
    ASSERT_EQ(zstd_decompress(encode_node_block<std::int32_t>(keys, coefficients), 4096, raw),
              DecodeStatus::ok);
    Bytes expected{0x01, 0x02, 0x01, 0x01};
    expected.resize(4 + 56, 0);
    expected[4 + 1] = 0x01;
    EXPECT_EQ(raw, expected);
}

TEST(NodeBlock, RoundTripsAnEmptyBlock) {
    const Bytes payload = encode_node_block<std::int32_t>({}, {});
    NodeBlock<std::int32_t> out;
    EXPECT_EQ(decode_node_block<std::int32_t>(payload, 0, small_layout, 0, out), DecodeStatus::ok);
    EXPECT_TRUE(out.keys.empty());
}

TEST(NodeBlock, CompressesSmoothDataWellBelowRaw) {
    // Details of a smooth field are small and alike: a full level in grid order.
    const common::WaveletLayout layout({128, 128, 128}, 4);
    std::vector<common::NodeKey> keys;
    std::vector<std::int32_t> coefficients;
    const common::Dims3 n = layout.nodes(2);
    for (std::int64_t z = 0; z < n[2]; ++z) {
        for (std::int64_t y = 0; y < n[1]; ++y) {
            for (std::int64_t x = 0; x < n[0]; ++x) {
                keys.push_back({2, {x, y, z}});
                for (int s = 0; s < 7; ++s) coefficients.push_back((x + 2 * y + s) % 5 - 2);
            }
        }
    }
    ASSERT_EQ(keys.size(), 32768u);
    const Bytes payload = encode_node_block<std::int32_t>(keys, coefficients);
    const std::size_t raw = 28 * keys.size();
    EXPECT_LT(payload.size(), raw / 4) << payload.size() << " of " << raw;
}

TEST(NodeBlock, QuantizedFloatsStayWithinHalfAStep) {
    std::mt19937 rng(3);
    const auto keys = random_nodes(small_layout, 400, rng);
    std::vector<float> coefficients(7 * keys.size());
    std::normal_distribution<float> g(0, 50);
    for (auto& c : coefficients) c = g(rng);
    for (double step : {0.01, 0.5, 3.0}) {
        const Bytes payload = encode_node_block<float>(keys, coefficients, step);
        NodeBlock<float> out;
        ASSERT_EQ(decode_node_block<float>(payload, keys.size(), small_layout, step, out),
                  DecodeStatus::ok);
        const auto want = by_key<float>(keys, coefficients);
        const auto got = by_key<float>(out.keys, out.coefficients);
        for (const auto& [k, v] : want) {
            for (int s = 0; s < 7; ++s) {
                // Half a step, plus float rounding of q · step.
                const double bound = step / 2 * (1 + 1e-9) + std::abs(v[s]) * 1e-6;
                ASSERT_LE(std::abs(double(v[s]) - double(got.at(k)[s])), bound) << step;
            }
        }
    }
}

TEST(NodeBlock, QuantizedIntegersStayWithinHalfAStepPlusRounding) {
    std::mt19937 rng(4);
    const auto keys = random_nodes(small_layout, 400, rng);
    std::vector<std::int32_t> coefficients(7 * keys.size());
    for (auto& c : coefficients) c = static_cast<std::int32_t>(rng() % 20001) - 10000;
    for (double step : {1.0, 2.5, 16.0, 100.0}) {
        const Bytes payload = encode_node_block<std::int32_t>(keys, coefficients, step);
        NodeBlock<std::int32_t> out;
        ASSERT_EQ(decode_node_block<std::int32_t>(payload, keys.size(), small_layout, step, out),
                  DecodeStatus::ok);
        const auto want = by_key<std::int32_t>(keys, coefficients);
        const auto got = by_key<std::int32_t>(out.keys, out.coefficients);
        for (const auto& [k, v] : want) {
            for (int s = 0; s < 7; ++s) {
                ASSERT_LE(std::abs(double(v[s]) - double(got.at(k)[s])), step / 2 + 0.5) << step;
            }
        }
        if (step == 1.0) {
            EXPECT_EQ(got, want);  // a step of 1 loses nothing for integers
        }
    }
}

TEST(NodeBlock, RefusesTheWrongNodeCount) {
    const std::vector<common::NodeKey> keys{{1, {0, 0, 0}}, {1, {1, 0, 0}}, {2, {3, 3, 3}}};
    const std::vector<std::int32_t> coefficients(21, 5);
    const Bytes payload = encode_node_block<std::int32_t>(keys, coefficients);
    NodeBlock<std::int32_t> out;
    std::string why;
    EXPECT_EQ(decode_node_block<std::int32_t>(payload, 2, small_layout, 0, out, &why),
              DecodeStatus::malformed);
    EXPECT_EQ(why, "node block: level 2: the block holds more than the expected 2 nodes");
    EXPECT_EQ(decode_node_block<std::int32_t>(payload, 4, small_layout, 0, out, &why),
              DecodeStatus::malformed);
    EXPECT_EQ(why, "node block: holds 3 nodes, expected 4");
    EXPECT_EQ(decode_node_block<std::int32_t>(payload, 70000, small_layout, 0, out, &why),
              DecodeStatus::too_large);
    EXPECT_EQ(why, "node block: 70000 nodes is over the 65536 limit");
}

TEST(NodeBlock, RefusesANodeOutsideTheGrid) {
    Bytes raw;
    append_group(raw, 0, {morton_code({7, 0, 0})});
    std::string why;
    EXPECT_EQ(decode_raw(raw, 1, small_layout, why), DecodeStatus::malformed);
    EXPECT_EQ(why, "node block: level 0: node (7, 0, 0) is outside the 7x5x5 node grid");
    // A delta that runs past 2^63.
    raw.clear();
    append_group(raw, 1, {1, std::uint64_t{1} << 63});
    EXPECT_EQ(decode_raw(raw, 2, small_layout, why), DecodeStatus::malformed);
    EXPECT_EQ(why, "node block: level 1: node 1 lies outside the grid");
}

TEST(NodeBlock, RefusesADuplicateNode) {
    Bytes raw;
    append_group(raw, 1, {5, 0});
    std::string why;
    EXPECT_EQ(decode_raw(raw, 2, small_layout, why), DecodeStatus::malformed);
    EXPECT_EQ(why, "node block: level 1: node (1, 0, 1) appears twice");
}

TEST(NodeBlock, RefusesALevelAtOrAboveL) {
    Bytes raw;
    append_group(raw, 3, {0});
    std::string why;
    EXPECT_EQ(decode_raw(raw, 1, small_layout, why), DecodeStatus::malformed);
    EXPECT_EQ(why, "node block: level 3 is not below the grid's 3 levels");
}

TEST(NodeBlock, RefusesLevelsOutOfOrderAndEmptyGroups) {
    Bytes raw;
    append_group(raw, 2, {0});
    append_group(raw, 1, {0});
    std::string why;
    EXPECT_EQ(decode_raw(raw, 2, small_layout, why), DecodeStatus::malformed);
    EXPECT_EQ(why, "node block: level 1 follows level 2 (levels must ascend)");
    raw = {0, 0};
    EXPECT_EQ(decode_raw(raw, 1, small_layout, why), DecodeStatus::malformed);
    EXPECT_EQ(why, "node block: level 0: a group of 0 nodes");
}

TEST(NodeBlock, RefusesShortCoefficientsAndCutVarints) {
    Bytes raw;
    append_group(raw, 0, {0, 1});
    raw.pop_back();
    std::string why;
    EXPECT_EQ(decode_raw(raw, 2, small_layout, why), DecodeStatus::malformed);
    EXPECT_EQ(why, "node block: level 0: 56 bytes of coefficients needed, 55 left");
    raw = {0, 1, 0x80};
    EXPECT_EQ(decode_raw(raw, 1, small_layout, why), DecodeStatus::malformed);
    EXPECT_EQ(why, "node block: level 0: the position of node 0 is cut off");
}

TEST(NodeBlock, AClaimedCountSizesNothingBeforeItsBytesArrive) {
    Bytes raw{0};
    append_varint(raw, 60000);
    std::string why;
    NodeBlock<std::int32_t> out;
    EXPECT_EQ(decode_node_block<std::int32_t>(zstd_compress(raw, 1), 60000, small_layout, 0,
                                              out, &why),
              DecodeStatus::malformed);
    EXPECT_EQ(why, "node block: level 0: 60000 nodes claimed, 0 bytes left");
    EXPECT_EQ(out.keys.capacity(), 0u);
    EXPECT_EQ(out.coefficients.capacity(), 0u);
}

TEST(NodeBlock, RefusesGarbageBytes) {
    std::mt19937 rng(5);
    Bytes garbage(200);
    for (auto& b : garbage) b = static_cast<std::uint8_t>(rng());
    NodeBlock<std::int32_t> out;
    std::string why;
    EXPECT_EQ(decode_node_block<std::int32_t>(garbage, 3, small_layout, 0, out, &why),
              DecodeStatus::malformed);
    EXPECT_EQ(why, "zstd: not a zstd frame");
    EXPECT_EQ(decode_node_block<std::int32_t>({}, 0, small_layout, 0, out, &why),
              DecodeStatus::malformed);

    // A good frame with a byte after it.
    Bytes payload = encode_node_block<std::int32_t>({}, {});
    payload.push_back(0);
    EXPECT_EQ(decode_node_block<std::int32_t>(payload, 0, small_layout, 0, out, &why),
              DecodeStatus::malformed);
    EXPECT_EQ(why, "zstd: 1 bytes after the frame");
}

TEST(NodeBlock, RefusesAZstdFrameClaimingAHugeSize) {
    // Magic, descriptor (8-byte content size, single segment), size 2^40, an empty raw last
    // block: refused on the stated size, before anything is allocated.
    Bytes frame{0x28, 0xb5, 0x2f, 0xfd, 0xe0};
    for (int i = 0; i < 8; ++i) frame.push_back(static_cast<std::uint8_t>((1ULL << 40) >> (8 * i)));
    frame.insert(frame.end(), {0x01, 0x00, 0x00});
    NodeBlock<std::int32_t> out;
    std::string why;
    EXPECT_EQ(decode_node_block<std::int32_t>(frame, 10, small_layout, 0, out, &why),
              DecodeStatus::too_large);
    EXPECT_EQ(why, "zstd: the frame claims 1099511627776 bytes, more than the " +
                       std::to_string(max_node_block_bytes(10)) + " allowed");

    // No content size stated at all (descriptor 0, window byte, empty raw last block).
    const Bytes unsized{0x28, 0xb5, 0x2f, 0xfd, 0x00, 0x00, 0x01, 0x00, 0x00};
    EXPECT_EQ(decode_node_block<std::int32_t>(unsized, 0, small_layout, 0, out, &why),
              DecodeStatus::malformed);
    EXPECT_EQ(why, "zstd: the frame does not state its size");
}

TEST(NodeBlock, RefusesABadQuantizationStep) {
    const Bytes payload = encode_node_block<std::int32_t>({}, {});
    NodeBlock<std::int32_t> out;
    std::string why;
    EXPECT_EQ(decode_node_block<std::int32_t>(payload, 0, small_layout, -1, out, &why),
              DecodeStatus::malformed);
    EXPECT_EQ(decode_node_block<std::int32_t>(payload, 0, small_layout, NAN, out, &why),
              DecodeStatus::malformed);
}

TEST(Approximation, RoundTripsInt32AndFloatExactly) {
    std::mt19937 rng(6);
    std::vector<std::int32_t> ints(2016);
    for (auto& v : ints) v = static_cast<std::int32_t>(rng());
    std::vector<std::int32_t> ints_back;
    ASSERT_EQ(decode_coefficients<std::int32_t>(encode_coefficients<std::int32_t>(ints),
                                                ints.size(), ints_back),
              DecodeStatus::ok);
    EXPECT_EQ(ints_back, ints);

    std::vector<float> floats(1000);
    for (auto& v : floats)
        v = std::bit_cast<float>(static_cast<std::uint32_t>(rng()) & 0x7f7fffffu);
    floats[3] = -0.0f;
    std::vector<float> floats_back;
    ASSERT_EQ(
        decode_coefficients<float>(encode_coefficients<float>(floats), floats.size(), floats_back),
        DecodeStatus::ok);
    ASSERT_EQ(floats_back.size(), floats.size());
    for (std::size_t i = 0; i < floats.size(); ++i) {
        ASSERT_EQ(std::bit_cast<std::uint32_t>(floats_back[i]),
                  std::bit_cast<std::uint32_t>(floats[i]));
    }
}

TEST(Approximation, RefusesTheWrongCellCount) {
    const std::vector<std::int32_t> values(100, 3);
    const Bytes payload = encode_coefficients<std::int32_t>(values);
    std::vector<std::int32_t> out;
    std::string why;
    EXPECT_EQ(decode_coefficients<std::int32_t>(payload, 101, out, &why), DecodeStatus::malformed);
    EXPECT_EQ(why, "approximation: 400 bytes, expected 404");
    EXPECT_EQ(decode_coefficients<std::int32_t>(payload, 99, out, &why), DecodeStatus::too_large);
    EXPECT_EQ(why, "zstd: the frame claims 400 bytes, more than the 396 allowed");
    EXPECT_EQ(decode_coefficients<std::int32_t>(payload, max_approximation_cells + 1, out, &why),
              DecodeStatus::too_large);
    EXPECT_EQ(why, "approximation: 4194305 cells is over the 4194304 limit");
}

}  // namespace
}  // namespace fovea::proto
