// fovea-client against a real fovea-server with the transfer-function flags of the shared
// option code: a label atlas drawn by value (--labels), Slicer's CT windows (--window-preset).

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <tuple>

#include "client/io/image_io.hpp"
#include "client/render/image.hpp"
#include "common/volume/volume_io.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::test {
namespace {

namespace fs = std::filesystem;

struct ClientRun {
    int code = -1;
    std::string err;
};

ClientRun run(const std::string& program, const std::string& args) {
    TempDir tmp;
    const std::string cmd = program + " " + args + " </dev/null >" + (tmp / "out").string() +
                            " 2>" + (tmp / "err").string();
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(tmp / "err")};
}

ClientRun client(const std::string& args) { return run(FOVEA_CLIENT_PATH, args); }

class LabelsClient : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        s_data = new TempDir();
        for (const char* f : {"aal.nii.gz", "brainsmall.den"}) {
            fs::create_symlink(require_dataset(f), *s_data / f);
        }
        s_server = new ServerProcess(FOVEA_SERVER_PATH, {"--data", s_data->path().string()});
    }
    static void TearDownTestSuite() {
        delete s_server;
        delete s_data;
    }
    static std::string server() { return "--server 127.0.0.1:" + std::to_string(s_server->port()); }
    static TempDir* s_data;
    static ServerProcess* s_server;
};
TempDir* LabelsClient::s_data = nullptr;
ServerProcess* LabelsClient::s_server = nullptr;

TEST_F(LabelsClient, TheCompleteAtlasShowsOnlyLabelColoursNeverABlend) {
    // A FreeSurfer-format table for AAL's values, each its own colour: none black (the
    // background) and none grey (r = g = b: 38v ≡ 7 mod 200 has no solution), so grey pixels
    // can only be coarse super-voxels.
    const auto aal = common::load_volume(require_dataset("aal.nii.gz").string());
    std::set<int> values;
    for (const std::uint8_t s : aal.samples<std::uint8_t>()) values.insert(s);
    TempDir tmp;
    std::set<std::tuple<int, int, int>> allowed = {{0, 0, 0}};
    {
        std::ofstream lut(tmp / "aal.txt");
        for (const int v : values) {
            if (v == 0) continue;
            const std::tuple<int, int, int> c = {40 + (v * 37) % 200, 40 + (v * 91) % 200,
                                                 40 + (v * 53 + 7) % 200};
            allowed.insert(c);
            lut << v << " region-" << v << ' ' << std::get<0>(c) << ' ' << std::get<1>(c) << ' '
                << std::get<2>(c) << " 0\n";
        }
    }
    // The whole stream, one pixel per voxel column along +x: every leaf is a voxel, every label
    // opaque (σ ≈ 13.8 a voxel), so each pixel is its first labelled voxel's colour exactly.
    const ClientRun r = client(server() + " --dataset aal --labels " + (tmp / "aal.txt").string() +
                               " --fovea 90,108,90 --view +x --out " + (tmp / "out").string());
    ASSERT_EQ(r.code, 0) << r.err;
    const auto rgb = client::to_rgb8(client::read_image(tmp / "out" / "final.png"));
    std::set<std::tuple<int, int, int>> seen;
    for (std::size_t i = 0; i + 2 < rgb.size(); i += 3) {
        const std::tuple<int, int, int> c = {rgb[i], rgb[i + 1], rgb[i + 2]};
        ASSERT_TRUE(allowed.count(c))
            << "pixel " << i / 3 << " is " << int(rgb[i]) << "," << int(rgb[i + 1]) << ","
            << int(rgb[i + 2]) << ": not a label's colour";
        seen.insert(c);
    }
    EXPECT_GT(seen.size(), 30u) << "the side view shows many regions";

    // Stopped at rate 2, the periphery is coarse: grey ("not yet resolved"), not labels.
    const ClientRun early =
        client(server() + " --dataset aal --labels " + (tmp / "aal.txt").string() +
               " --fovea 90,108,90 --until rate=2 --out " + (tmp / "early").string());
    ASSERT_EQ(early.code, 0) << early.err;
    const auto early_rgb = client::to_rgb8(client::read_image(tmp / "early" / "final.png"));
    std::size_t grey = 0;
    for (std::size_t i = 0; i + 2 < early_rgb.size(); i += 3) {
        grey += early_rgb[i] > 0 && early_rgb[i] == early_rgb[i + 1] &&
                early_rgb[i] == early_rgb[i + 2];
    }
    EXPECT_GT(grey, 5000u);

    // A malformed table: the file and the line, before connecting (exit 1).
    std::ofstream(tmp / "bad.txt") << "0 Unknown 0 0 0 0\n1 Region 1 2\n";
    const ClientRun bad = client(server() + " --dataset aal --fovea 1,1,1 --labels " +
                                 (tmp / "bad.txt").string() + " --out " + (tmp / "b").string());
    EXPECT_NE(bad.code, 0);
    EXPECT_NE(bad.err.find("bad.txt:2:"), std::string::npos) << bad.err;
}

TEST_F(LabelsClient, AWindowPresetIsItsWindowAndLevel) {
    TempDir tmp;
    const std::string common = server() +
                               " --dataset brainsmall --fovea 64,64,40 --until rate=4 --size 64"
                               " --tf grayscale --out ";
    const ClientRun preset = client(common + (tmp / "p").string() + " --window-preset ct-brain");
    ASSERT_EQ(preset.code, 0) << preset.err;
    const ClientRun wl = client(common + (tmp / "wl").string() + " --window 100 --level 50");
    ASSERT_EQ(wl.code, 0) << wl.err;
    const ClientRun bone = client(common + (tmp / "b").string() + " --window-preset ct-bone");
    ASSERT_EQ(bone.code, 0) << bone.err;
    EXPECT_EQ(slurp(tmp / "p" / "final.png"), slurp(tmp / "wl" / "final.png"));
    EXPECT_NE(slurp(tmp / "p" / "final.png"), slurp(tmp / "b" / "final.png"));
    const ClientRun both =
        client(common + (tmp / "x").string() + " --window-preset ct-brain --tf-range 0,1");
    EXPECT_EQ(both.code, 2);
    const ClientRun unknown = client(common + (tmp / "y").string() + " --window-preset ct-liver");
    EXPECT_EQ(unknown.code, 2);
    EXPECT_NE(unknown.err.find("ct-abdomen (W 350, L 40)"), std::string::npos) << unknown.err;
}

#ifdef FOVEA_VIEW_PATH
TEST_F(LabelsClient, FoveaViewTakesTheSameFlagsAndRefusesBadOnesBeforeAnyWindow) {
    TempDir tmp;
    std::ofstream(tmp / "bad.txt")
        << "    0 0 0 0 0 0 0 \"Clear Label\"\n    1 255 0 0 1 1 \"Short\"\n";
    const std::string common = server() + " --dataset aal --fovea 1,2,3 --size 64 ";
    const ClientRun bad = run(FOVEA_VIEW_PATH, common + "--labels " + (tmp / "bad.txt").string());
    EXPECT_EQ(bad.code, 1);
    EXPECT_NE(bad.err.find("bad.txt:2:"), std::string::npos) << bad.err;
    const ClientRun both = run(FOVEA_VIEW_PATH, common + "--labels distinct --tf hot");
    EXPECT_EQ(both.code, 2) << both.err;
    const ClientRun unknown = run(FOVEA_VIEW_PATH, common + "--window-preset ct-liver");
    EXPECT_EQ(unknown.code, 2) << unknown.err;
    EXPECT_NE(unknown.err.find("ct-brain (W 100, L 50)"), std::string::npos) << unknown.err;
}
#endif

}  // namespace
}  // namespace fovea::test
