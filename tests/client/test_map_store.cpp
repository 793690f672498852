// MapStore against hostile streams (issue 10): MapOpened and TileBatch written by hand from
// PROTOCOL.md §3.12–3.13 and §4.4–4.5. A refusal is a FormatError naming the message and the
// field, thrown before any allocation beyond the limits of §7.1; the largest single request
// the process makes is watched through a replaced operator new.

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <limits>
#include <new>

#include "client/map/map_store.hpp"
#include "common/util/errors.hpp"
#include "proto/node_codec.hpp"
#include "tests/support/hand_bytes.hpp"

namespace {
std::atomic<std::size_t> g_largest_request{0};
}  // namespace

// Every new/new[] of the binary goes through these two; the rest forward to them.
void* operator new(std::size_t n) {
    std::size_t seen = g_largest_request.load(std::memory_order_relaxed);
    while (n > seen && !g_largest_request.compare_exchange_weak(seen, n)) {
    }
    if (void* p = std::malloc(n ? n : 1)) return p;
    throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace fovea::client::map {
namespace {

using test::HandBytes;
using test::zigzag;

proto::MapOpened opened(const HandBytes& raw_topology, std::uint32_t total_tiles = 16) {
    proto::MapOpened m;
    m.west = -5;
    m.south = -5;
    m.side_deg = 10;
    m.zooms = 4;
    m.units_per_tile = 256;
    m.total_tiles = total_tiles;
    m.topology = proto::zstd_compress(raw_topology.data(), 1);
    return m;
}

HandBytes arcs_topology(std::initializer_list<std::uint64_t> points) {
    HandBytes t;
    t.varint(0).varint(points.size());
    for (auto p : points) t.varint(p);
    t.varint(0);
    return t;
}

proto::TileBatch batch(const std::vector<std::array<std::uint64_t, 3>>& triples,
                       std::uint32_t tile_count = 1) {
    HandBytes raw;
    raw.u8(0).varint(0).varint(0).varint(1).varint(0).varint(triples.size());
    for (const auto& [d, x, y] : triples) raw.varint(d).varint(x).varint(y);
    proto::TileBatch b;
    b.shell = 1;
    b.complete_rate = 1;
    b.tile_count = tile_count;
    b.payload = proto::zstd_compress(raw.data(), 1);
    return b;
}

/// Runs f, expecting a FormatError whose message holds every one of `words`.
template <class F>
void expect_format_error(F&& f, std::initializer_list<const char*> words) {
    try {
        f();
        ADD_FAILURE() << "no error";
    } catch (const common::FormatError& e) {
        for (const char* w : words)
            EXPECT_NE(std::string(e.what()).find(w), std::string::npos) << w << " in " << e.what();
    }
}

TEST(MapStore, ATwoToThe30PointMapOpenedIsRefusedBeforeAnyLargeAllocation) {
    // 2^30 points made the store ask for 24 GiB; 2^27 and 2^28 really committed gigabytes.
    for (std::uint64_t points :
         {std::uint64_t{1} << 27, std::uint64_t{1} << 28, std::uint64_t{1} << 30}) {
        g_largest_request = 0;
        MapStore store;
        expect_format_error([&] { store.open(opened(arcs_topology({points}))); },
                            {"MapOpened.topology", "arc points", "over the map's limit"});
        EXPECT_FALSE(store.is_open());
        EXPECT_LT(g_largest_request.load(), std::size_t{1} << 20) << points;
    }
    // Many arcs that pass one by one: their sum is refused at the arc that crosses 2^24.
    g_largest_request = 0;
    MapStore store;
    expect_format_error(
        [&] {
            store.open(opened(arcs_topology({1u << 23, 1u << 23, 2})));
        },
        {"MapOpened.topology", "2 more after 16777216"});
    EXPECT_LT(g_largest_request.load(), std::size_t{1} << 20);
}

TEST(MapStore, AMapAtThePointLimitCostsOnlyWhatArrives) {
    // Σ = 2^24 exactly is allowed, but nothing is sized by it until a vertex of an arc comes.
    g_largest_request = 0;
    MapStore store;
    store.open(opened(arcs_topology({5, proto::max_map_points - 5})));
    EXPECT_LT(g_largest_request.load(), std::size_t{1} << 20);
    store.apply(batch({{1, zigzag(3), zigzag(4)}, {2, zigzag(1), zigzag(1)}}));
    EXPECT_EQ(store.vertices_held(), 2u);
    EXPECT_LT(g_largest_request.load(), std::size_t{1} << 20);
    const auto map = store.assemble();
    ASSERT_EQ(map.arcs[0].size(), 2u);
    EXPECT_TRUE(map.arcs[1].empty());
}

TEST(MapStore, AVertexDeltaOfTwoToThe64MinusOneIsAFormatErrorNotAWrite) {
    MapStore store;
    store.open(opened(arcs_topology({5})));
    expect_format_error(
        [&] {
            store.apply(batch({{1, 0, 0}, {std::numeric_limits<std::uint64_t>::max(), 0, 0}}));
        },
        {"TileBatch.payload", "vertex index delta 18446744073709551615"});
    // A delta of M − 2^32 + 1 picked the index M (one past the arc) through the 32-bit cast.
    const std::uint64_t wrap = 5 - (std::uint64_t{1} << 32) + 1;
    expect_format_error(
        [&] {
            store.apply(batch({{1, 0, 0}, {wrap, 0, 0}}));
        },
        {"TileBatch.payload", "out of order or range"});
    EXPECT_EQ(store.vertices_held(), 0u) << "a refused batch adds nothing";
}

TEST(MapStore, RefusesAVertexTwiceAndMoreTilesThanTheStreamHolds) {
    MapStore store;
    store.open(opened(arcs_topology({5}), 2));
    store.apply(batch({{1, 0, 0}}));
    expect_format_error(
        [&] {
            store.apply(batch({{1, 0, 0}}));
        },
        {"TileBatch.payload", "vertex 0 of arc 0 received twice"});
    // One tile applied (the refused batch counts for nothing); two more would make three.
    expect_format_error(
        [&] {
            store.apply(batch({{2, 0, 0}}, 2));
        },
        {"TileBatch.tile_count", "MapOpened.total_tiles 2"});
}

TEST(MapStore, RefusesAStepOutOfTheGrid) {
    MapStore store;
    store.open(opened(arcs_topology({5})));
    const std::uint64_t e = 256u << 3;  // units_per_tile · 2^(zooms − 1)
    expect_format_error(
        [&] {
            store.apply(batch({{1, zigzag(std::int64_t(e)), 0}}));
        },
        {"TileBatch.payload", "outside the grid"});
    expect_format_error(
        [&] {
            store.apply(batch({{1, std::uint64_t(-1), 0}}));
        },
        {"TileBatch.payload", "outside the grid"});
    store.apply(batch({{1, zigzag(std::int64_t(e - 1)), zigzag(std::int64_t(e - 1))}}));
    EXPECT_EQ(store.vertices_held(), 1u);
}

TEST(MapStore, RefusesAMapOpenedWithFieldsOutOfRange) {
    MapStore store;
    auto m = opened(arcs_topology({5}));
    m.zooms = 0;
    expect_format_error([&] { store.open(m); }, {"MapOpened.zooms", "0"});
    m.zooms = 4;
    m.units_per_tile = 1u << 21;
    expect_format_error([&] { store.open(m); }, {"MapOpened.units_per_tile", "2097152"});
}

}  // namespace
}  // namespace fovea::client::map
