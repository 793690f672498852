// fovea-tool run as a process, its output and exit codes matched (STYLE.md: CLI tools tested by
// running them).

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "common/foveal/fovea.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/volume/volume_io.hpp"
#include "common/wavelet/super_voxel_leaves.hpp"
#include "common/wavelet/wavelet_volume.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::common {
namespace {

struct ToolRun {
    int code = -1;
    std::string out, err;
};

std::string read_file(const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

/// Runs fovea-tool with `args`; `prefix` goes before the program (e.g. "env NAME=VALUE ").
ToolRun run_tool(const std::string& args, const std::string& prefix = "") {
    test::TempDir tmp;
    const std::string cmd = prefix + std::string(FOVEA_TOOL_PATH) + " " + args + " >" +
                            (tmp / "out").string() + " 2>" + (tmp / "err").string();
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read_file(tmp / "out"),
            read_file(tmp / "err")};
}

std::string ch2() { return test::require_dataset("ch2.nii.gz").string(); }

TEST(FoveaTool, InfoPrintsTheFactsOfCh2) {
    const ToolRun r = run_tool("info " + ch2());
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("dims: 181 x 217 x 181\n"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("type: u8\n"), std::string::npos);
    EXPECT_NE(r.out.find("spacing_mm: 1 1 1\n"), std::string::npos);
    EXPECT_NE(r.out.find("range: 0 254\n"), std::string::npos);
    EXPECT_NE(r.out.find("levels: 4 (default: smallest L with ceil(max dim / 2^L) <= 16)\n"),
              std::string::npos);
    EXPECT_NE(r.out.find("padded: 192 x 224 x 192\n"), std::string::npos);
}

TEST(FoveaTool, InfoTakesPhantomSpecsAndLevels) {
    const ToolRun r = run_tool("info phantom:marschner-lobb:40x20x10 --levels 1");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("dims: 40 x 20 x 10\n"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("levels: 1 (--levels)\n"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("approximation: 20 x 10 x 5\n"), std::string::npos) << r.out;
}

TEST(FoveaTool, TransformReportsALosslessRoundTrip) {
    const ToolRun r = run_tool("transform " + test::require_dataset("brainsmall.den").string());
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("round_trip: lossless\n"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("max_abs_error: 0"), std::string::npos) << r.out;
}

TEST(FoveaTool, FoveateWritesTheExactRateRVolume) {
    test::TempDir tmp;
    const auto out = tmp / "ch2-rate2.nrrd";
    const ToolRun r =
        run_tool("foveate " + ch2() + " --fovea 90,108,90 --rate 2 --out " + out.string());
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("wrote: " + out.string()), std::string::npos);
    const Volume written = load_volume(out.string());
    // Independent of the tool's path: full-grid reconstruction of the brute-force rate-2 set.
    const Volume source = load_volume(ch2());
    const auto wv = WaveletVolume<std::int32_t>::forward(source);
    NodeSet<std::int32_t> set;
    const auto grid = volume_level_grid(wv.layout());
    const auto gamma = fovea_from_voxel({90, 108, 90});
    for (int l = 0; l < grid.levels(); ++l)
        for (std::int64_t z = 0; z < grid.counts[l][2]; ++z)
            for (std::int64_t y = 0; y < grid.counts[l][1]; ++y)
                for (std::int64_t x = 0; x < grid.counts[l][0]; ++x)
                    if (effective_foveal_distance(grid, l, {x, y, z}, gamma) < 2)
                        set.insert({l, {x, y, z}}, wv.node({l, {x, y, z}}));
    EXPECT_EQ(written, reconstruct_volume<std::int32_t>(wv.header(), wv.approximation(), set));
    EXPECT_EQ(written.spacing(), source.spacing());
    EXPECT_NE(written, source);  // rate 2 is not the whole volume
}

TEST(FoveaTool, ConvertWritesAPhantomOfTheTypeAsked) {
    test::TempDir tmp;
    for (const char* type : {"u8", "u16"}) {
        const auto out = tmp / (std::string(type) + ".nrrd");
        const ToolRun r = run_tool("convert phantom:shepp-logan:24 --type " + std::string(type) +
                                   " --out " + out.string());
        ASSERT_EQ(r.code, 0) << r.err;
        EXPECT_NE(r.out.find("wrote: " + out.string()), std::string::npos) << r.out;
    }
    const Volume u8 = load_volume((tmp / "u8.nrrd").string());
    const Volume u16 = load_volume((tmp / "u16.nrrd").string());
    EXPECT_EQ(u8, load_volume("phantom:shepp-logan:24"));
    ASSERT_EQ(u16.type(), ScalarType::u16);
    EXPECT_EQ(u16.value_range().second, 65535);
    // The same densities, quantised 257 times finer: u16 / 257 rounds to the u8 sample.
    const auto a = u8.samples<std::uint8_t>();
    const auto b = u16.samples<std::uint16_t>();
    for (std::size_t i = 0; i < a.size(); ++i) {
        ASSERT_LE(std::abs(double(b[i]) / 257.0 - double(a[i])), 0.51) << i;
    }
    const ToolRun bad =
        run_tool("convert " + ch2() + " --type u16 --out " + (tmp / "x.nrrd").string());
    EXPECT_EQ(bad.code, 2);
    EXPECT_NE(bad.err.find("--type applies to phantoms"), std::string::npos) << bad.err;
    const ToolRun unknown =
        run_tool("convert phantom:shepp-logan:8 --type u12 --out " + (tmp / "x.nrrd").string());
    EXPECT_EQ(unknown.code, 2);
    EXPECT_NE(unknown.err.find("--type 'u12'"), std::string::npos) << unknown.err;
}

TEST(FoveaTool, FoveateWritesASliceImage) {
    test::TempDir tmp;
    const auto out = tmp / "slice.png";
    const ToolRun r = run_tool("foveate " + ch2() +
                               " --fovea-mm 0,0,0 --rate 3 --slice z=72 --out " + out.string());
    ASSERT_EQ(r.code, 0) << r.err;
    auto in = OIIO::ImageInput::open(out.string());
    ASSERT_TRUE(in) << OIIO::geterror();
    EXPECT_EQ(in->spec().width, 181);
    EXPECT_EQ(in->spec().height, 217);
}

TEST(FoveaTool, AnImageModuleThatCannotLoadIsNamedAndOnlyImageWorkFails) {
    test::TempDir tmp;
    const std::string bogus = (tmp / "libfovea_image_oiio.so").string();
    std::ofstream(bogus) << "not a shared object";
    const std::string with_bogus_module = "env FOVEA_IMAGE_MODULE=" + bogus + " ";
    // Without images the tool never loads the module.
    ToolRun r = run_tool("info phantom:marschner-lobb:16", with_bogus_module);
    EXPECT_EQ(r.code, 0) << r.err;
    // With one it says which file failed, and writes nothing.
    r = run_tool("foveate phantom:shepp-logan:32 --fovea 1,2,3 --rate 1 --slice z=3 --out " +
                     (tmp / "t.png").string(),
                 with_bogus_module);
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("cannot load the image module (libfovea_image_oiio.so, OpenImageIO)"),
              std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find(bogus + ": "), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(tmp / "t.png"));
    // The same run with the module found works.
    r = run_tool("foveate phantom:shepp-logan:32 --fovea 1,2,3 --rate 1 --slice z=3 --out " +
                 (tmp / "t.png").string());
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(std::filesystem::exists(tmp / "t.png"));
}

TEST(FoveaTool, ErrorsNameTheProblemAndExitNonZero) {
    ToolRun r = run_tool("info /nonexistent/brain.nii.gz");
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("/nonexistent/brain.nii.gz"), std::string::npos) << r.err;

    r = run_tool("foveate " + ch2() + " --fovea 181,0,0 --rate 2 --out /tmp/never.nrrd");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--fovea 181,0,0 is outside the volume (dims 181x217x181)"),
              std::string::npos)
        << r.err;

    r = run_tool("info phantom:teapot:64");
    EXPECT_NE(r.code, 0);
    EXPECT_NE(r.err.find("phantom:teapot:64"), std::string::npos) << r.err;

    r = run_tool("foveate phantom:shepp-logan:32 --fovea 1,2,3 --out /tmp/never.nrrd");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--rate"), std::string::npos) << r.err;

    r = run_tool("foveate phantom:shepp-logan:32 --fovea 1,2,3 --rate 1 --slice w=3 --out x.png");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--slice 'w=3'"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace fovea::common
