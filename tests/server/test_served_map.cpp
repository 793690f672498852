// The map pyramid cache: built once, read back on later starts identically, rebuilt when damaged.

#include <gtest/gtest.h>

#include <fstream>

#include "server/served_map.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::server {
namespace {

TEST(ServedMap, ASecondLoadReadsTheCacheAndServesTheSameTiles) {
    test::TempDir cache;
    std::vector<std::string> log;
    auto logger = [&](const std::string& l) { log.push_back(l); };
    const auto file = test::require_dataset("states-10m.json");
    const auto built = ServedMap::load("states-10m", file, cache.path(), logger);
    EXPECT_FALSE(built->from_cache());
    const auto cached = ServedMap::load("states-10m", file, cache.path(), logger);
    EXPECT_TRUE(cached->from_cache());
    EXPECT_EQ(cached->opened(), built->opened());
    EXPECT_EQ(cached->topology().arc_points, built->topology().arc_points);
    ASSERT_EQ(cached->topology().features.size(), built->topology().features.size());
    std::size_t tiles = 0;
    for (int z = 0; z < built->zooms(); ++z) {
        for (std::int64_t y = 0; y < (1 << z); ++y) {
            for (std::int64_t x = 0; x < (1 << z); ++x) {
                const auto* a = built->tile({z, x, y});
                const auto* b = cached->tile({z, x, y});
                ASSERT_EQ(a == nullptr, b == nullptr);
                if (!a) continue;
                ++tiles;
                ASSERT_EQ(a->runs.size(), b->runs.size());
                for (std::size_t r = 0; r < a->runs.size(); ++r) {
                    EXPECT_EQ(a->runs[r].vertices, b->runs[r].vertices);
                    EXPECT_EQ(a->runs[r].points, b->runs[r].points);
                }
            }
        }
    }
    EXPECT_EQ(tiles, built->opened().total_tiles);
}

TEST(ServedMap, ADamagedCacheIsRebuiltNotServed) {
    test::TempDir cache;
    std::vector<std::string> log;
    auto logger = [&](const std::string& l) { log.push_back(l); };
    const auto file = test::require_dataset("states-10m.json");
    ServedMap::load("states-10m", file, cache.path(), logger);
    std::filesystem::path written;
    for (const auto& f : std::filesystem::directory_iterator(cache.path())) written = f.path();
    std::filesystem::resize_file(written, std::filesystem::file_size(written) - 10);
    const auto again = ServedMap::load("states-10m", file, cache.path(), logger);
    EXPECT_FALSE(again->from_cache());
    ASSERT_FALSE(log.empty());
    EXPECT_NE(log.back().find("rebuilding"), std::string::npos) << log.back();
}

}  // namespace
}  // namespace fovea::server
