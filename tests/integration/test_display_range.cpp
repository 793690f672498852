// The display range end to end (protocol version 3): a real fovea-server computes the data's
// 1st–99th percentiles, sends them to version-3 sessions only, and fovea-client lays a preset
// over them by default; older peers on either side keep the whole value range.

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <regex>

#include "client/io/image_io.hpp"
#include "client/net/connection.hpp"
#include "common/volume/volume_io.hpp"
#include "tests/support/fake_server.hpp"
#include "tests/support/percentile_reference.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

struct ClientRun {
    int code = -1;
    std::string out, err;
};

ClientRun client(const std::string& args) {
    TempDir tmp;
    const std::string cmd = std::string(FOVEA_CLIENT_PATH) + " " + args + " </dev/null >" +
                            (tmp / "out").string() + " 2>" + (tmp / "err").string();
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(tmp / "out"), slurp(tmp / "err")};
}

// The percentiles by a sort of every voxel of the data set's file (not the server's code).
std::pair<double, double> reference(const char* file) {
    return sorted_percentiles(common::load_volume(require_dataset(file).string()), 1, 99);
}

// Mean of the picture's channels: how bright the default is next to the whole range.
double mean_of(const fs::path& png) {
    const client::Image image = client::read_image(png);
    double sum = 0;
    for (float v : image.rgb) sum += v;
    return image.rgb.empty() ? 0 : sum / double(image.rgb.size());
}

class DisplayRange : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        s_data = new TempDir();
        for (const char* f : {"ch2.nii.gz", "inia19-t1-brain.nii.gz"}) {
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
TempDir* DisplayRange::s_data = nullptr;
ServerProcess* DisplayRange::s_server = nullptr;

TEST_F(DisplayRange, ListPrintsThePercentilesOfEachVolume) {
    const ClientRun r = client("list " + server());
    ASSERT_EQ(r.code, 0) << r.err;
    for (const auto& [name, file] :
         {std::pair{"ch2", "ch2.nii.gz"}, std::pair{"inia19-t1-brain", "inia19-t1-brain.nii.gz"}}) {
        std::smatch m;
        const std::regex line(std::string("\\n?") + name +
                              "  volume .* display ([-0-9.e+]+)\\.\\.([-0-9.e+]+)\\n");
        ASSERT_TRUE(std::regex_search(r.out, m, line)) << r.out;
        const auto [lo, hi] = reference(file);
        // The list prints 6 significant digits.
        EXPECT_NEAR(std::stod(m[1]), lo, 1e-5 * std::max(1.0, std::abs(lo))) << name;
        EXPECT_NEAR(std::stod(m[2]), hi, 1e-5 * std::max(1.0, std::abs(hi))) << name;
        EXPECT_LT(lo, hi) << name;
    }
}

TEST_F(DisplayRange, OnlyVersion3SessionsCarryItAndItIsTheExactPercentiles) {
    const auto [lo, hi] = reference("inia19-t1-brain.nii.gz");
    struct Case {
        std::uint16_t min, max, expected;
    };
    for (const Case c : {Case{1, 1, 1}, Case{1, 2, 2}, Case{2, 2, 2}, Case{1, 3, 3}, Case{3, 3, 3},
                         Case{1, 9, 3}}) {
        SCOPED_TRACE("Hello " + std::to_string(c.min) + ".." + std::to_string(c.max));
        auto con = client::Connection::connect("127.0.0.1", s_server->port(), 5s);
        con->send(proto::Hello{c.min, c.max, "display-range test", ""});
        const auto welcome = client::expect_message<proto::Welcome>(*con, 10s);
        EXPECT_EQ(welcome.version, c.expected);
        con->send(proto::ListDatasets{});
        const auto list = client::expect_message<proto::DatasetList>(*con, 10s);
        ASSERT_FALSE(list.datasets.empty());
        proto::Open open;
        open.dataset = "inia19-t1-brain";
        open.fovea = {proto::FoveaKind::voxel, {10, 10, 10}};
        con->send(open);
        const auto opened = client::expect_message<proto::Opened>(*con, 30s);
        if (c.expected < 3) {
            for (const auto& d : list.datasets) EXPECT_FALSE(d.display) << d.name;
            EXPECT_FALSE(opened.display);
        } else {
            for (const auto& d : list.datasets) EXPECT_TRUE(d.display) << d.name;
            ASSERT_TRUE(opened.display);
            EXPECT_EQ(opened.display->lo, lo);
            EXPECT_EQ(opened.display->hi, hi);
        }
        con->send(proto::Close{});
    }
}

TEST_F(DisplayRange, APresetSpansThePercentilesByDefaultAndFullIsTheWholeRange) {
    // The float template: its brain sits far below the brightest voxel, so the whole range
    // draws it dark.
    TempDir tmp;
    const auto [lo, hi] = reference("inia19-t1-brain.nii.gz");
    const std::string common = server() +
                               " --dataset inia19-t1-brain --fovea 84,103,64 --until rate=4"
                               " --size 96 --quiet --out ";
    char range[96];
    std::snprintf(range, sizeof range, " --tf-range %.17g,%.17g", lo, hi);
    for (const auto& [dir, extra] :
         {std::pair{"default", ""}, std::pair{"full", " --tf-range full"},
          std::pair{"display", " --tf-range display"},
          std::pair{"explicit", static_cast<const char*>(range)}}) {
        const ClientRun r = client(common + (tmp / dir).string() + extra);
        ASSERT_EQ(r.code, 0) << dir << ": " << r.err;
    }
    const std::string picture = slurp(tmp / "default" / "final.png");
    EXPECT_EQ(picture, slurp(tmp / "explicit" / "final.png"));
    EXPECT_EQ(picture, slurp(tmp / "display" / "final.png"));
    EXPECT_NE(picture, slurp(tmp / "full" / "final.png"));
    const double bright = mean_of(tmp / "default" / "final.png");
    const double dark = mean_of(tmp / "full" / "final.png");
    EXPECT_GT(bright, 1.5 * dark) << bright << " vs " << dark;
}

TEST_F(DisplayRange, AParaViewFileKeepsTheWholeRangeUnlessDisplayIsAsked) {
    TempDir tmp;
    std::ofstream(tmp / "ramp.json") << R"([{"Name": "ramp", "ColorSpace": "RGB",
        "RGBPoints": [0, 0, 0, 0, 1, 1, 1, 1], "Points": [0, 0, 0.5, 0, 1, 1, 0.5, 0]}])";
    const std::string common = server() +
                               " --dataset inia19-t1-brain --fovea 84,103,64 --until rate=4"
                               " --size 64 --quiet --tf " +
                               (tmp / "ramp.json").string() + " --out ";
    for (const auto& [dir, extra] :
         {std::pair{"default", ""}, std::pair{"full", " --tf-range full"},
          std::pair{"display", " --tf-range display"}}) {
        const ClientRun r = client(common + (tmp / dir).string() + extra);
        ASSERT_EQ(r.code, 0) << dir << ": " << r.err;
    }
    EXPECT_EQ(slurp(tmp / "default" / "final.png"), slurp(tmp / "full" / "final.png"));
    EXPECT_NE(slurp(tmp / "default" / "final.png"), slurp(tmp / "display" / "final.png"));
}

TEST_F(DisplayRange, KeywordsAndAWindowCannotBeGivenTogether) {
    const ClientRun r =
        client(server() + " --dataset ch2 --fovea 1,1,1 --tf-range full --window 10 --level 5");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--tf-range full and --window/--level both set the range"),
              std::string::npos)
        << r.err;
}

TEST(DisplayRangeOldServer, AVersion1ServerGivesNoneSoEveryDefaultIsTheWholeRange) {
    // The fake server speaks version 1 (its Welcome and Opened are written by hand from the
    // version-1 layouts): the client decodes them and falls back to [value_min, value_max].
    TempDir tmp;
    HandBytes done;
    done.u64(0).u32(0);
    for (const auto& [dir, extra] :
         {std::pair{"default", ""}, std::pair{"full", " --tf-range full"},
          std::pair{"display", " --tf-range display"}}) {
        FakeServer fake({small_volume_opened(180), hand_frame(12, done.data())});
        const ClientRun r = client("--server 127.0.0.1:" + std::to_string(fake.port()) +
                                   " --dataset v --fovea 1,1,1 --size 32 --quiet --tf grayscale"
                                   " --out " +
                                   (tmp / dir).string() + extra);
        ASSERT_EQ(r.code, 0) << dir << ": " << r.err;
    }
    ASSERT_FALSE(slurp(tmp / "default" / "final.png").empty());
    EXPECT_EQ(slurp(tmp / "default" / "final.png"), slurp(tmp / "full" / "final.png"));
    EXPECT_EQ(slurp(tmp / "default" / "final.png"), slurp(tmp / "display" / "final.png"));
}

}  // namespace
}  // namespace fovea::test
