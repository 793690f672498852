// The preprocessing cache: built once, mapped later, rebuilt when the source changes.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

#include "common/volume/volume_io.hpp"
#include "server/served_volume.hpp"
#include "tests/support/percentile_reference.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::server {
namespace {

struct Logged {
    std::vector<std::string> lines;
    TransformCache::Log log() {
        return [this](const std::string& l) { lines.push_back(l); };
    }
    bool contains(const std::string& s) const {
        for (const auto& l : lines)
            if (l.find(s) != std::string::npos) return true;
        return false;
    }
};

TEST(TransformCache, BuildsOnceThenMapsAndServesTheSameCoefficients) {
    test::TempDir data, cache;
    const auto source = test::random_volume({21, 17, 9}, common::ScalarType::u16, 2);
    common::write_volume(source, data / "v.nrrd");
    const CatalogEntry entry{"v", proto::DatasetKind::volume, (data / "v.nrrd").string()};
    Logged first;
    const auto built = TransformCache(cache.path(), first.log()).load(entry, 2);
    EXPECT_TRUE(first.contains("preprocessing v"));
    Logged second;
    const auto mapped = TransformCache(cache.path(), second.log()).load(entry, 2);
    EXPECT_TRUE(second.contains("cache: v mapped from"));
    EXPECT_FALSE(second.contains("preprocessing"));

    const auto wv = common::WaveletVolume<std::int32_t>::forward(source, 2);
    for (const auto* served : {built.get(), mapped.get()}) {
        EXPECT_EQ(served->header(), wv.header());
        EXPECT_EQ(served->value_max(), source.value_range().second);
        const auto a = served->approximation<std::int32_t>();
        EXPECT_TRUE(
            std::equal(a.begin(), a.end(), wv.approximation().begin(), wv.approximation().end()));
        for (int level = 0; level < 2; ++level) {
            const auto d = served->details<std::int32_t>(level);
            EXPECT_TRUE(
                std::equal(d.begin(), d.end(), wv.details(level).begin(), wv.details(level).end()));
        }
    }
}

TEST(TransformCache, RebuildsWhenTheSourceOrTheLevelsChange) {
    test::TempDir data, cache;
    common::write_volume(test::random_volume({8, 8, 8}, common::ScalarType::u8, 1), data / "v.nii");
    const CatalogEntry entry{"v", proto::DatasetKind::volume, (data / "v.nii").string()};
    Logged log;
    TransformCache tc(cache.path(), log.log());
    const auto a = tc.load(entry, 1);
    common::write_volume(test::random_volume({8, 8, 8}, common::ScalarType::u8, 2), data / "v.nii");
    const auto b = tc.load(entry, 1);
    EXPECT_NE(a->key(), b->key());
    const auto c = tc.load(entry, 2);
    EXPECT_NE(b->key(), c->key());
    // Each build replaced the stale file of the same data set: one .fvc left.
    int files = 0;
    for (const auto& f : std::filesystem::directory_iterator(cache.path())) {
        files += f.path().extension() == ".fvc";
    }
    EXPECT_EQ(files, 1);
}

TEST(TransformCache, AMetaImagesKeyCoversItsDataFileAndAFoldersItsSidecar) {
    // The samples of head.mhd are in head.raw, and a stack folder's spacing in volume.json:
    // changing either must change the key, or a stale transform would be served.
    test::TempDir data;
    std::ofstream(data / "head.mhd") << "ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\n"
                                        "ElementType = MET_UCHAR\nElementDataFile = head.raw\n";
    std::ofstream(data / "head.raw") << "abcdefgh";
    const auto before = TransformCache::key_for((data / "head.mhd").string(), 1);
    std::ofstream(data / "head.raw") << "abcdefgX";
    EXPECT_NE(TransformCache::key_for((data / "head.mhd").string(), 1), before);

    std::filesystem::create_directories(data / "stack");
    std::ofstream(data / "stack" / "s0.png") << "x";
    std::ofstream(data / "stack" / "volume.json") << R"({"spacing": [1, 1, 1]})";
    const auto stack_before = TransformCache::key_for((data / "stack").string(), 1);
    std::ofstream(data / "stack" / "volume.json") << R"({"spacing": [1, 1, 2]})";
    EXPECT_NE(TransformCache::key_for((data / "stack").string(), 1), stack_before);
}

TEST(TransformCache, ACorruptCacheFileIsRebuiltNotServed) {
    test::TempDir data, cache;
    common::write_volume(test::random_volume({8, 8, 8}, common::ScalarType::i16, 1),
                         data / "v.nrrd");
    const CatalogEntry entry{"v", proto::DatasetKind::volume, (data / "v.nrrd").string()};
    Logged log;
    TransformCache(cache.path(), log.log()).load(entry, 1);
    std::filesystem::path file;
    for (const auto& f : std::filesystem::directory_iterator(cache.path())) file = f.path();
    std::filesystem::resize_file(file, std::filesystem::file_size(file) - 8);  // truncated
    Logged again;
    const auto served = TransformCache(cache.path(), again.log()).load(entry, 1);
    EXPECT_TRUE(again.contains("rebuilding"));
    EXPECT_TRUE(again.contains("preprocessing v"));
    std::string why;
    EXPECT_TRUE(ServedVolume::map_file(file, served->key(), &why)) << why;
}

TEST(TransformCache, CarriesTheDisplayRangeThroughTheCacheFile) {
    test::TempDir data, cache;
    const auto source = test::random_volume({19, 13, 11}, common::ScalarType::u16, 5);
    common::write_volume(source, data / "v.nrrd");
    const CatalogEntry entry{"v", proto::DatasetKind::volume, (data / "v.nrrd").string()};
    Logged first, second;
    const auto built = TransformCache(cache.path(), first.log()).load(entry, 1);
    EXPECT_TRUE(first.contains("display range"));
    const auto mapped = TransformCache(cache.path(), second.log()).load(entry, 1);
    ASSERT_TRUE(second.contains("mapped from"));
    const auto expected = test::sorted_percentiles(source, 1, 99);
    for (const auto* served : {built.get(), mapped.get()}) {
        EXPECT_EQ(served->display_lo(), expected.first);
        EXPECT_EQ(served->display_hi(), expected.second);
        EXPECT_LT(served->display_lo(), served->display_hi());
    }
}

// The cache file the server finds for `entry` after one load.
std::filesystem::path only_file(const test::TempDir& cache) {
    std::filesystem::path file;
    for (const auto& f : std::filesystem::directory_iterator(cache.path())) file = f.path();
    return file;
}

void patch(const std::filesystem::path& file, std::size_t offset, const void* bytes,
           std::size_t n) {
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(offset));
    f.write(static_cast<const char*>(bytes), static_cast<std::streamsize>(n));
}

TEST(TransformCache, AVersion1CacheIsRebuiltAndRemoved) {
    test::TempDir data, cache;
    common::write_volume(test::random_volume({8, 8, 8}, common::ScalarType::u8, 3), data / "v.nii");
    const CatalogEntry entry{"v", proto::DatasetKind::volume, (data / "v.nii").string()};
    Logged log;
    TransformCache(cache.path(), log.log()).load(entry, 1);
    // What a version-1 server left: its own key in the name, version 1 in the header.
    const auto old = cache.path() / ("v." + std::string(32, 'a') + ".fvc");
    std::filesystem::rename(only_file(cache), old);
    const std::uint32_t v1 = 1;
    patch(old, 8, &v1, 4);
    std::string why;
    EXPECT_FALSE(ServedVolume::map_file(old, {}, &why));
    EXPECT_NE(why.find("cache format version 1"), std::string::npos) << why;
    Logged again;
    const auto served = TransformCache(cache.path(), again.log()).load(entry, 1);
    EXPECT_TRUE(again.contains("preprocessing v"));
    EXPECT_FALSE(std::filesystem::exists(old));
    EXPECT_LE(served->display_lo(), served->display_hi());
}

TEST(TransformCache, ADamagedDisplayRangeIsRebuiltNotServed) {
    test::TempDir data, cache;
    common::write_volume(test::random_volume({8, 8, 8}, common::ScalarType::u8, 4), data / "v.nii");
    const CatalogEntry entry{"v", proto::DatasetKind::volume, (data / "v.nii").string()};
    Logged log;
    const auto built = TransformCache(cache.path(), log.log()).load(entry, 1);
    const auto file = only_file(cache);
    for (const double bad : {std::numeric_limits<double>::quiet_NaN(), built->value_max() + 1}) {
        patch(file, 192, &bad, 8);
        std::string why;
        EXPECT_FALSE(ServedVolume::map_file(file, built->key(), &why)) << bad;
        EXPECT_NE(why.find("display range"), std::string::npos) << why;
        Logged again;
        const auto served = TransformCache(cache.path(), again.log()).load(entry, 1);
        EXPECT_TRUE(again.contains("rebuilding")) << bad;
        EXPECT_EQ(served->display_hi(), built->display_hi());
    }
}

TEST(TransformCache, AVolumeWithoutFiniteSamplesStillLoads) {
    // Its display range is (0, 0): nothing to take percentiles of. The server must not stop on
    // such a file (the client refuses its NaN value range in Opened, as before).
    test::TempDir data, cache;
    common::Volume v({4, 4, 4}, common::ScalarType::f32);
    for (float& x : v.samples<float>()) x = std::numeric_limits<float>::quiet_NaN();
    common::write_volume(v, data / "nan.nrrd");
    Logged log;
    const auto served =
        TransformCache(cache.path(), log.log())
            .load({"nan", proto::DatasetKind::volume, (data / "nan.nrrd").string()}, 1);
    EXPECT_EQ(served->display_lo(), 0);
    EXPECT_EQ(served->display_hi(), 0);
}

TEST(TransformCache, WithoutAFolderItServesFromMemory) {
    Logged log;
    const auto served = TransformCache({}, log.log())
                            .load({"p", proto::DatasetKind::volume, "phantom:shepp-logan:32"}, -1);
    EXPECT_EQ(served->header().layout.levels(), 1);
    EXPECT_EQ(served->total_nodes(), 16u * 16 * 16);
}

TEST(ServedVolume, MapFileRefusesWrongFilesWithAReason) {
    test::TempDir dir;
    std::ofstream(dir / "junk.fvc") << std::string(600, 'x');
    std::string why;
    EXPECT_FALSE(ServedVolume::map_file(dir / "junk.fvc", {}, &why));
    EXPECT_NE(why.find("bad magic"), std::string::npos) << why;
    EXPECT_FALSE(ServedVolume::map_file(dir / "missing.fvc", {}, &why));
    EXPECT_NE(why.find("cannot open"), std::string::npos) << why;
}

}  // namespace
}  // namespace fovea::server
