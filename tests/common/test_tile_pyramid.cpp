// The map tile pyramid on us-atlas and on synthetic maps (issue 5): nested simplification,
// no crossings at any zoom, every vertex in exactly one tile.

#include <gtest/gtest.h>

#include <set>

#include "common/geo/tile_pyramid.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::common::geo {
namespace {

TilePyramid counties() {
    static const TilePyramid p =
        TilePyramid::build(read_map(test::require_dataset("counties-10m.json")));
    return p;
}

TEST(TilePyramid, NoZoomOfTheUsCountiesGainsACrossing) {
    const TilePyramid p = counties();
    ASSERT_EQ(p.arcs().size(), 9869u);
    // The quantised data has a few of its own (arcs folded back onto themselves).
    const std::size_t inherent = p.crossings_at_zoom(p.zooms() - 1);
    EXPECT_LE(inherent, 30u);
    for (int z = 0; z < p.zooms(); ++z) {
        EXPECT_LE(p.crossings_at_zoom(z), inherent) << "zoom " << z;
    }
}

TEST(TilePyramid, ZoomsAreNestedAndKeepArcEndPoints) {
    const TilePyramid p = counties();
    std::size_t previous = 0;
    for (int z = 0; z < p.zooms(); ++z) {
        std::size_t kept = 0;
        for (std::uint32_t a = 0; a < p.arcs().size(); ++a) {
            const auto& f = p.first_zoom()[a];
            EXPECT_EQ(f.front(), 0) << "arc end points are kept from zoom 0";
            EXPECT_EQ(f.back(), 0);
            for (auto v : f) kept += v <= z;
        }
        EXPECT_GE(kept, previous) << "a finer zoom keeps every coarser vertex";
        previous = kept;
    }
    std::size_t all = 0;
    for (const auto& a : p.arcs()) all += a.size();
    EXPECT_EQ(previous, all) << "the finest zoom keeps everything";
}

TEST(TilePyramid, EveryVertexIsInExactlyOneTileThatContainsIt) {
    const TilePyramid p = counties();
    std::set<std::pair<std::uint32_t, std::uint32_t>> seen;
    for (const auto& [key, runs] : p.tiles()) {
        for (const auto& run : runs) {
            for (auto v : run.vertices) {
                EXPECT_TRUE(seen.insert({run.arc, v}).second) << "vertex sent twice";
                EXPECT_EQ(p.first_zoom()[run.arc][v], key.zoom);
                EXPECT_EQ(p.tile_of(p.arcs()[run.arc][v], key.zoom), key);
            }
        }
    }
    std::size_t all = 0;
    for (const auto& a : p.arcs()) all += a.size();
    EXPECT_EQ(seen.size(), all);
}

TEST(TilePyramid, ASharedBorderIsOneArcInBothCounties) {
    // Hartford (09003) and Tolland (09013) share a border: some arc is in both rings, so
    // whatever a zoom keeps of it, it keeps for both.
    const TilePyramid p = counties();
    auto arcs_of = [&](const std::string& id) {
        std::set<std::uint32_t> arcs;
        for (const auto& f : p.map().features)
            if (f.id == id)
                for (const auto& poly : f.polygons)
                    for (const auto& ring : poly.rings)
                        for (const auto& r : ring.arcs) arcs.insert(r.arc);
        return arcs;
    };
    const auto a = arcs_of("09003"), b = arcs_of("09013");
    std::vector<std::uint32_t> shared;
    std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(shared));
    EXPECT_FALSE(shared.empty());
}

TEST(TilePyramid, ASimplificationThatWouldCrossIsUndone) {
    // A zig-zag arc about y = 0 with a short arc standing inside one of its teeth: simplifying
    // the zig-zag to its chord would cut through the short arc.
    MapData map;
    std::vector<LonLat> zig{{0, 0}};
    for (int i = 1; i < 20; ++i) zig.push_back({0.01 * i, (i % 2) ? 0.003 : -0.003});
    zig.push_back({0.2, 0});
    map.arcs.push_back(zig);
    map.arcs.push_back({{0.09, -0.001}, {0.09, 0.002}});  // crosses the chord, not the teeth
    map.arcs.push_back({{0, 1}, {1, 1}});                 // sets the extent
    const TilePyramid p = TilePyramid::build(map, {5, 256, 256});
    EXPECT_EQ(count_crossings({p.arcs()[0], p.arcs()[1]}), 0u) << "the finest zoom is clean";
    for (int z = 0; z < p.zooms(); ++z) EXPECT_EQ(p.crossings_at_zoom(z), 0u) << z;
}

TEST(TilePyramid, CountsCrossingsExactly) {
    EXPECT_EQ(count_crossings({{{0, 0}, {10, 10}}, {{0, 10}, {10, 0}}}), 1u);
    EXPECT_EQ(count_crossings({{{0, 0}, {10, 10}}, {{10, 10}, {20, 0}}}), 0u) << "shared end";
    EXPECT_EQ(count_crossings({{{0, 0}, {10, 0}}, {{5, 0}, {15, 0}}}), 1u) << "overlap";
    EXPECT_EQ(count_crossings({{{0, 0}, {10, 0}, {10, 10}, {5, -5}}}), 1u) << "self";
}

}  // namespace
}  // namespace fovea::common::geo
