// Label transfer functions on the real atlases of Debian's mricron-data (AAL, Brodmann): every
// value the atlas holds gets its own label's colour, exactly, from the baked table.

#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <map>
#include <set>
#include <tuple>

#include "client/render/transfer_function.hpp"
#include "common/volume/volume_io.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::client {
namespace {

std::set<int> values_of(const common::Volume& v) {
    std::set<int> values;
    for (const std::uint8_t s : v.samples<std::uint8_t>()) values.insert(s);
    return values;
}

TEST(LabelsOnAtlases, EveryAalValueTakesItsOwnEntryFromAFreeSurferTable) {
    const auto aal = common::load_volume(test::require_dataset("aal.nii.gz").string());
    ASSERT_EQ(aal.type(), common::ScalarType::u8);
    const std::set<int> values = values_of(aal);
    ASSERT_GT(values.size(), 100u);  // AAL: 116 regions and the background

    // A FreeSurfer-format table for the atlas's values, colours from the value's bits, so each
    // differs, and every third value left out (those must come out grey).
    test::TempDir dir;
    const auto lut = dir / "aal_lut.txt";
    std::map<int, std::tuple<int, int, int>> colour;
    {
        std::ofstream out(lut);
        out << "#No. Label Name: R G B A\n0 Unknown 0 0 0 0\n";
        for (const int v : values) {
            if (v == 0 || v % 3 == 0) continue;
            colour[v] = {(v * 37) % 256, (v * 91) % 256, (v * 53) % 256};
            out << v << " region-" << v << ' ' << std::get<0>(colour[v]) << ' '
                << std::get<1>(colour[v]) << ' ' << std::get<2>(colour[v]) << " 0\n";
        }
    }
    const auto tf = TransferFunction::from_spec("labels:" + lut.string(), 0, 255, 1);
    const auto [lo, hi] = aal.value_range();
    const BakedTransferFunction baked(tf, lo, hi, true);
    std::size_t checked = 0;
    for (const std::uint8_t s : aal.samples<std::uint8_t>()) {
        const TfSample& got = baked.lookup(s);
        if (s == 0) {
            ASSERT_EQ(got, TfSample{});
        } else if (const auto it = colour.find(s); it != colour.end()) {
            ASSERT_EQ(got.r, float(std::get<0>(it->second) / 255.0)) << int(s);
            ASSERT_EQ(got.g, float(std::get<1>(it->second) / 255.0)) << int(s);
            ASSERT_EQ(got.b, float(std::get<2>(it->second) / 255.0)) << int(s);
            ASSERT_GT(got.sigma, 10.f);  // opaque
            ++checked;
        } else {
            ASSERT_EQ(got.r, 0.5f) << int(s);
        }
    }
    EXPECT_GT(checked, 100000u);
}

TEST(LabelsOnAtlases, DistinctColoursTellEveryBrodmannAreaApart) {
    const auto ba = common::load_volume(test::require_dataset("brodmann.nii.gz").string());
    const std::set<int> values = values_of(ba);
    ASSERT_GT(values.size(), 40u);
    const auto tf = TransferFunction::from_spec("labels:distinct", 0, 255, 1);
    const auto [lo, hi] = ba.value_range();
    const BakedTransferFunction baked(tf, lo, hi, true);
    std::set<std::tuple<float, float, float>> colours;
    for (const int v : values) {
        if (v == 0) continue;
        const TfSample& s = baked.lookup(v);
        EXPECT_TRUE(colours.insert({s.r, s.g, s.b}).second) << "area " << v;
    }
    EXPECT_EQ(baked.lookup(0), TfSample{});
}

}  // namespace
}  // namespace fovea::client
