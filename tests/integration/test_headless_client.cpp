// fovea-client run as a process against a real fovea-server (issue 4): frames, replay of the
// committed recordings, the exact rate-R volume, fovea moves from stdin, and clear failures.

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "client/io/image_io.hpp"
#include "client/render/reference_renderers.hpp"
#include "client/render/transfer_function.hpp"
#include "common/foveal/fovea.hpp"
#include "common/volume/volume_io.hpp"
#include "proto/recording.hpp"
#include "tests/client/render_fixtures.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::test {
namespace {

namespace fs = std::filesystem;

struct ClientRun {
    int code = -1;
    std::string out, err;
};

// Runs fovea-client with `args`; `stdin_text` is fed to its standard input.
ClientRun client(const std::string& args, const std::string& stdin_text = "") {
    TempDir tmp;
    std::ofstream(tmp / "in") << stdin_text;
    const std::string cmd = std::string(FOVEA_CLIENT_PATH) + " " + args + " <" +
                            (tmp / "in").string() + " >" + (tmp / "out").string() + " 2>" +
                            (tmp / "err").string();
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(tmp / "out"), slurp(tmp / "err")};
}

std::string server_arg(const ServerProcess& s) {
    return "--server 127.0.0.1:" + std::to_string(s.port());
}

class HeadlessClient : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        s_data = new TempDir();
        for (const char* f : {"ch2.nii.gz", "brainsmall.den"}) {
            fs::create_symlink(require_dataset(f), *s_data / f);
        }
        s_server = new ServerProcess(FOVEA_SERVER_PATH, {"--data", s_data->path().string()});
    }
    static void TearDownTestSuite() {
        delete s_server;
        delete s_data;
    }
    static TempDir* s_data;
    static ServerProcess* s_server;
};
TempDir* HeadlessClient::s_data = nullptr;
ServerProcess* HeadlessClient::s_server = nullptr;

TEST_F(HeadlessClient, WritesRefiningFramesAndAFinalEqualToTheFullStraightforwardRender) {
    TempDir out;
    const ClientRun r =
        client(server_arg(*s_server) +
               " --dataset ch2 --fovea 90,108,90 --every 30ms --bandwidth 40M --out " +
               out.path().string() + " --tf-range full");  // the reference's 0..254 below
    ASSERT_EQ(r.code, 0) << r.err;
    const auto frames = nlohmann::json::parse(slurp(out / "frames.json"));
    ASSERT_GE(frames.size(), 3u) << "a capped stream refines over several frames";
    // One copy of each held coefficient: the octree's 40 bytes a node (a group of 8 cells) and
    // at most one 8 MiB growth step beyond them.
    const auto& last = frames.back();
    const std::uint64_t held_nodes = last["nodes"], octree = last["octree_bytes"];
    EXPECT_GE(octree, 40 * held_nodes);
    EXPECT_LE(octree, 40 * held_nodes + (std::uint64_t{8} << 20) + (std::uint64_t{64} << 10));
    ASSERT_TRUE(last.contains("memory"));
    EXPECT_LE(last["memory"]["private_bytes"].get<std::uint64_t>(),
              last["memory"]["rss_bytes"].get<std::uint64_t>());
    EXPECT_LE(last["memory"]["pss_bytes"].get<std::uint64_t>(),
              last["memory"]["rss_bytes"].get<std::uint64_t>());
    EXPECT_GE(last["memory"]["anonymous_bytes"].get<std::uint64_t>(), octree);
    std::uint64_t nodes = 0;
    for (const auto& f : frames) {
        EXPECT_TRUE(fs::exists(out / f["file"].get<std::string>()));
        EXPECT_GE(f["nodes"].get<std::uint64_t>(), nodes) << "frames only refine";
        nodes = f["nodes"];
        for (const char* key :
             {"t_ms", "bytes_wire", "bytes_coefficients", "rate", "render_ms", "visits"}) {
            EXPECT_TRUE(f.contains(key)) << key;
        }
    }
    EXPECT_EQ(frames.back()["file"], "final.png");
    EXPECT_EQ(nodes, 1035837u);

    // The straightforward method on the original voxels, rendered here independently.
    const common::Volume ch2 = common::load_volume(require_dataset("ch2.nii.gz").string());
    const auto wv = common::WaveletVolume<std::int32_t>::forward(ch2);
    const auto held = hold_rate_set(wv, {90, 108, 90}, INFINITY);
    const auto tf = client::BakedTransferFunction(
        client::TransferFunction::preset("mri-brain", 0, 254, 1), 0, 254, true);
    client::RenderSettings settings;
    const auto columns = client::trace_straightforward<std::int32_t>(
        held.header, held.approximation, held.nodes, held.octree, tf, settings,
        common::fovea_from_voxel({90, 108, 90}));
    const client::Image reference = client::finish_image(
        columns, client::ViewGeometry(ch2.dims(), ch2.spacing(), settings.index_view, 0), settings);
    const client::Image final_image = client::read_image(out / "final.png");
    ASSERT_EQ(final_image.width, reference.width);
    ASSERT_EQ(final_image.height, reference.height);
    const auto expected = client::to_rgb8(reference);
    const auto got = client::to_rgb8(final_image);
    int worst = 0;
    for (std::size_t i = 0; i < got.size(); ++i)
        worst = std::max(worst, std::abs(got[i] - expected[i]));
    EXPECT_LE(worst, 1) << "8-bit difference from the full-resolution straightforward render";
}

void expect_replay_matches(const std::string& name, const std::string& options) {
    const fs::path data = test_data_dir() / "replay";
    TempDir out;
    const ClientRun r = client("replay " + (data / (name + ".fvs")).string() + " " + options +
                               " --out " + out.path().string());
    ASSERT_EQ(r.code, 0) << r.err;
    std::size_t compared = 0;
    for (const auto& golden : fs::directory_iterator(data / name)) {
        const fs::path mine = out / golden.path().filename();
        ASSERT_TRUE(fs::exists(mine)) << mine;
        EXPECT_EQ(slurp(mine), slurp(golden.path())) << name << "/" << golden.path().filename();
        ++compared;
    }
    EXPECT_GE(compared, 3u);
    std::size_t written = 0;
    for (const auto& f : fs::directory_iterator(out.path()))
        written += f.path().extension() == ".png";
    EXPECT_EQ(written, compared) << "the replay wrote the same set of frames";
}

TEST(Replay, CommittedRecordingsGiveTheLiveRunsFramesByteForByte) {
    expect_replay_matches("ch2-rate6", "--size 96 --every 40ms");
    expect_replay_matches("brainsmall-rate10",
                          "--size 64 --every 30ms --view -z --tf grayscale "
                          "--emphasis gain=3,radius=15");
}

TEST(Replay, ATruncatedRecordingRendersWhatItHoldsAndSaysWhereItEnds) {
    TempDir tmp;
    const std::string bytes = slurp(test_data_dir() / "replay" / "brainsmall-rate10.fvs");
    std::ofstream(tmp / "cut.fvs", std::ios::binary) << bytes.substr(0, bytes.size() * 2 / 3);
    const ClientRun r =
        client("replay " + (tmp / "cut.fvs").string() + " --out " + (tmp / "o").string());
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("recording ends inside record"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("(truncated)"), std::string::npos) << r.err;
    EXPECT_TRUE(fs::exists(tmp / "o" / "final.png"));
}

TEST_F(HeadlessClient, LiveRunAndItsRecordingGiveTheSameImages) {
    TempDir tmp;
    const std::string opts = " --size 80 --every 25ms --view +y --tf ct-soft-tissue";
    // The recording inside the --out folder, which does not exist yet (the README's own line).
    const ClientRun live =
        client(server_arg(*s_server) + " --dataset brainsmall --fovea 20,100,40" +
               " --bandwidth 5M --record " + (tmp / "live" / "r.fvs").string() + opts +
               " --out " + (tmp / "live").string());
    ASSERT_EQ(live.code, 0) << live.err;
    EXPECT_NE(live.out.find("frames and the final picture in"), std::string::npos) << live.out;
    const ClientRun replay = client("replay " + (tmp / "live" / "r.fvs").string() + opts +
                                    " --out " + (tmp / "replay").string());
    ASSERT_EQ(replay.code, 0) << replay.err;
    std::size_t n = 0;
    for (const auto& f : fs::directory_iterator(tmp / "live")) {
        if (f.path().extension() != ".png") continue;
        EXPECT_EQ(slurp(f.path()), slurp(tmp / "replay" / f.path().filename()))
            << f.path().filename();
        ++n;
    }
    EXPECT_GE(n, 2u);
}

// A tick shorter than the handshake (connect, Hello, Opened): the live run must cut its first
// frames where its replay does. It used to feed the handshake without looking at the clock, so
// on a loaded machine (the handshake outlasting the 25 ms tick above) the live run drew a frame
// one tick before its replay did, and the test above failed now and then.
TEST_F(HeadlessClient, ATickShorterThanTheHandshakeCutsTheFramesItsReplayCuts) {
    TempDir tmp;
    const std::string opts = " --size 48 --every 1ms --until rate=3";
    const ClientRun live = client(server_arg(*s_server) + " --dataset brainsmall --fovea 20,100,40" +
                                  " --record " + (tmp / "r.fvs").string() + opts + " --out " +
                                  (tmp / "live").string());
    ASSERT_EQ(live.code, 0) << live.err;
    const ClientRun replay =
        client("replay " + (tmp / "r.fvs").string() + opts + " --out " + (tmp / "replay").string());
    ASSERT_EQ(replay.code, 0) << replay.err;
    const auto live_log = nlohmann::json::parse(slurp(tmp / "live" / "frames.json"));
    const auto replay_log = nlohmann::json::parse(slurp(tmp / "replay" / "frames.json"));
    ASSERT_EQ(live_log.size(), replay_log.size());
    for (std::size_t i = 0; i < live_log.size(); ++i) {
        EXPECT_EQ(live_log[i]["file"], replay_log[i]["file"]) << i;
        EXPECT_EQ(live_log[i]["nodes"], replay_log[i]["nodes"]) << i;
        if (live_log[i]["cut"] != "final") EXPECT_EQ(live_log[i]["t_ms"], replay_log[i]["t_ms"]) << i;
        const std::string file = live_log[i]["file"];
        EXPECT_EQ(slurp(tmp / "live" / file), slurp(tmp / "replay" / file)) << file;
    }
    EXPECT_GE(live_log.size(), 2u) << "tick frames besides the final one";
}

// The frames.json fields a replay must reproduce (the rest are timings and memory; the final
// frame's time is when it was drawn).
std::vector<nlohmann::json> cut_log(const fs::path& dir) {
    std::vector<nlohmann::json> out;
    for (const auto& e : nlohmann::json::parse(slurp(dir / "frames.json"))) {
        out.push_back({{"file", e["file"]},
                       {"cut", e["cut"]},
                       {"t_ms", e["cut"] == "final" ? nlohmann::json() : e["t_ms"]},
                       {"nodes", e["nodes"]},
                       {"rate", e["rate"]},
                       {"bytes_wire", e["bytes_wire"]}});
    }
    return out;
}

TEST_F(HeadlessClient, RateCutsAreRecordedAndAReplayCutsTheSameFrames) {
    TempDir tmp;
    // Ticks far apart, so every frame but the final one is a rate cut.
    const std::string opts = " --size 64 --every 20s --view -y";
    const ClientRun live =
        client(server_arg(*s_server) +
               " --dataset brainsmall --fovea 60,40,30 --until rate=10"
               " --bandwidth 2M --cut rates --record " +
               (tmp / "r.fvs").string() + opts + " --out " + (tmp / "live").string());
    ASSERT_EQ(live.code, 0) << live.err;
    const auto live_log = cut_log(tmp / "live");
    std::size_t rate_cuts = 0;
    std::uint32_t previous_rate = 0;
    for (const auto& e : live_log) {
        if (e["cut"] != "rate") continue;
        ++rate_cuts;
        EXPECT_GT(e["rate"].get<std::uint32_t>(), previous_rate) << e.dump();
        previous_rate = e["rate"].get<std::uint32_t>();
    }
    EXPECT_GE(rate_cuts, 2u) << nlohmann::json(live_log).dump();
    EXPECT_EQ(live_log.back()["cut"], "final");

    // Without --cut: the recording's markers decide.
    const ClientRun replay =
        client("replay " + (tmp / "r.fvs").string() + opts + " --out " + (tmp / "replay").string());
    ASSERT_EQ(replay.code, 0) << replay.err;
    EXPECT_EQ(cut_log(tmp / "replay"), live_log);
    std::size_t n = 0;
    for (const auto& f : fs::directory_iterator(tmp / "live")) {
        if (f.path().extension() != ".png") continue;
        EXPECT_EQ(slurp(f.path()), slurp(tmp / "replay" / f.path().filename()))
            << f.path().filename();
        ++n;
    }
    EXPECT_EQ(n, live_log.size());

    // A damaged marker: the error names the file, the record and what is wrong with it.
    std::string bytes = slurp(tmp / "r.fvs");
    const std::vector<std::uint8_t> raw(bytes.begin(), bytes.end());
    proto::RecordingReader reader(raw);
    proto::RecordedFrame record;
    std::size_t at = 0, index = 0;
    while (true) {
        const std::size_t start = reader.offset();
        ASSERT_TRUE(reader.next(record)) << reader.stop_reason();
        ++index;
        if (record.kind == proto::RecordKind::cut) {
            at = start;
            break;
        }
    }
    std::fill(bytes.begin() + std::ptrdiff_t(at + 12), bytes.begin() + std::ptrdiff_t(at + 20),
              '\0');
    std::ofstream(tmp / "bad.fvs", std::ios::binary) << bytes;
    const ClientRun bad =
        client("replay " + (tmp / "bad.fvs").string() + opts + " --out " + (tmp / "bad").string());
    EXPECT_EQ(bad.code, 1);
    EXPECT_NE(bad.err.find((tmp / "bad.fvs").string() + ": record " + std::to_string(index) +
                           " at byte " + std::to_string(at) +
                           ": a cut record names no frame record (0) (malformed)"),
              std::string::npos)
        << bad.err;
}

TEST_F(HeadlessClient, UntilRateHoldsExactlyTheRateRVolume) {
    TempDir tmp;
    const ClientRun r = client(server_arg(*s_server) +
                               " --dataset ch2 --fovea 60,120,90 --until rate=3 "
                               "--save-volume " +
                               (tmp / "held.nrrd").string() + " --out " + (tmp / "o").string());
    ASSERT_EQ(r.code, 0) << r.err;
    const common::Volume ch2 = common::load_volume(require_dataset("ch2.nii.gz").string());
    const auto wv = common::WaveletVolume<std::int32_t>::forward(ch2);
    const auto held = hold_rate_set(wv, {60, 120, 90}, 3);
    const common::Volume saved = common::load_volume((tmp / "held.nrrd").string());
    EXPECT_EQ(saved, held.octree.rasterize());
    EXPECT_EQ(saved.spacing(), ch2.spacing());
    EXPECT_EQ(saved.type(), common::ScalarType::u8);
}

TEST_F(HeadlessClient, StandardInputMovesTheFovea) {
    TempDir tmp;
    const ClientRun r = client(server_arg(*s_server) +
                                   " --dataset ch2 --fovea 10,10,10 --bandwidth 20M "
                                   "--every 50ms --out " +
                                   (tmp / "o").string(),
                               "fovea 150,200,150\n");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("1035837 nodes"), std::string::npos) << r.out;
    for (int i = 0;
         i < 50 && s_server->log().find(", 1 fovea moves (1 applied)") == std::string::npos; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    EXPECT_NE(s_server->log().find(", 1 fovea moves (1 applied)"), std::string::npos)
        << s_server->log();
}

TEST_F(HeadlessClient, ListsTheDataSets) {
    const ClientRun r = client("list " + server_arg(*s_server));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("ch2  volume  181x217x181  u8"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("brainsmall  volume  128x128x84  u8"), std::string::npos) << r.out;
}

TEST_F(HeadlessClient, WritesExrWhenAsked) {
    TempDir tmp;
    const ClientRun r = client(server_arg(*s_server) +
                               " --dataset brainsmall --fovea 1,2,3 --until "
                               "rate=2 --format exr --out " +
                               tmp.path().string());
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::exists(tmp / "final.exr"));
}

TEST_F(HeadlessClient, SlicesThroughTheFoveaEveryFrame) {
    TempDir tmp;
    const ClientRun r = client(server_arg(*s_server) +
                               " --dataset ch2 --fovea 60,120,90 --until rate=6 --size 64"
                               " --bandwidth 1M --every 20ms --slices --window 120 --level 60"
                               " --out " + (tmp / "s").string());
    ASSERT_EQ(r.code, 0) << r.err;
    // Beside every frame its three slices, and beside the final picture too.
    std::vector<std::string> stems = {"final"};
    for (const auto& f : fs::directory_iterator(tmp / "s")) {
        const std::string name = f.path().filename().string();
        if (name.rfind("frame_", 0) == 0) stems.push_back(name.substr(6, name.size() - 10));
    }
    EXPECT_GE(stems.size(), 2u) << "at least one frame before the final picture";
    for (const auto& stem : stems) {
        for (const char* plane : {"axial", "coronal", "sagittal"}) {
            EXPECT_TRUE(fs::exists(tmp / "s" / ("slice_" + std::string(plane) + "_" + stem + ".png")))
                << plane << " " << stem;
        }
    }
    // Neurological is the mirror image: another file.
    const ClientRun n = client(server_arg(*s_server) +
                               " --dataset ch2 --fovea 60,120,90 --until rate=4 --size 64"
                               " --slices --neurological --out " + (tmp / "n").string());
    ASSERT_EQ(n.code, 0) << n.err;
    EXPECT_NE(slurp(tmp / "s" / "slice_axial_final.png"), slurp(tmp / "n" / "slice_axial_final.png"));
}

TEST_F(HeadlessClient, SubcommandHelpNamesTheOptionsTheyTakeFromTheMainCommand) {
    const ClientRun replay = client("replay --help");
    EXPECT_EQ(replay.code, 0);
    EXPECT_NE(replay.out.find("--window/--level"), std::string::npos) << replay.out;
    EXPECT_NE(replay.out.find("--view"), std::string::npos) << replay.out;
    const ClientRun map = client("map --help");
    EXPECT_EQ(map.code, 0);
    EXPECT_NE(map.out.find("--fovea LON,LAT"), std::string::npos) << map.out;
    const ClientRun main = client("--help");
    EXPECT_NE(main.out.find("default mri-brain"), std::string::npos) << main.out;
}

TEST_F(HeadlessClient, AProgressLineOnRequestAndNoneWhenQuiet) {
    TempDir tmp;
    const std::string common = server_arg(*s_server) +
                               " --dataset brainsmall --fovea 64,64,40 --until rate=6 --size 32 --out ";
    const ClientRun shown = client(common + (tmp / "a").string() + " --progress");
    ASSERT_EQ(shown.code, 0) << shown.err;
    // The last line is the whole stream's: every node the rate-6 set holds, and its rate.
    EXPECT_NE(shown.err.find("nodes, rate 6 complete"), std::string::npos) << shown.err;
    EXPECT_NE(shown.err.find("Mbit/s\n"), std::string::npos) << shown.err;
    // Not a terminal and not asked: nothing (and --quiet wins over --progress).
    const ClientRun plain = client(common + (tmp / "b").string());
    EXPECT_EQ(plain.err.find("Mbit/s"), std::string::npos) << plain.err;
    const ClientRun quiet = client(common + (tmp / "c").string() + " --progress --quiet");
    EXPECT_EQ(quiet.err.find("Mbit/s"), std::string::npos) << quiet.err;
}

TEST_F(HeadlessClient, WindowLevelIsTheRangeTheTransferFunctionSpans) {
    TempDir tmp;
    const std::string common = server_arg(*s_server) +
                               " --dataset brainsmall --fovea 64,64,40 --until rate=4 --size 64"
                               " --tf grayscale --out ";
    const ClientRun wl = client(common + (tmp / "wl").string() + " --window 100 --level 50");
    ASSERT_EQ(wl.code, 0) << wl.err;
    const ClientRun range = client(common + (tmp / "range").string() + " --tf-range 0,100");
    ASSERT_EQ(range.code, 0) << range.err;
    const ClientRun whole = client(common + (tmp / "whole").string() + " --tf-range full");
    ASSERT_EQ(whole.code, 0) << whole.err;
    EXPECT_EQ(slurp(tmp / "wl" / "final.png"), slurp(tmp / "range" / "final.png"));
    EXPECT_NE(slurp(tmp / "wl" / "final.png"), slurp(tmp / "whole" / "final.png"));
    const ClientRun half = client(common + (tmp / "half").string() + " --window 100");
    EXPECT_EQ(half.code, 2);
    EXPECT_NE(half.err.find("--window and --level go together"), std::string::npos) << half.err;
}

TEST_F(HeadlessClient, FailuresAreOneClearLineAndANonZeroExit) {
    TempDir tmp;
    ClientRun r =
        client("--server 127.0.0.1:1 --dataset ch2 --fovea 1,1,1 --out " + tmp.path().string());
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("cannot connect to fovea-server at 127.0.0.1:1"), std::string::npos)
        << r.err;
    // The server's refusal of a name or a fovea the user gave is a usage error, as a bad
    // option is: exit 2 in every program.
    r = client(server_arg(*s_server) + " --dataset nope --fovea 1,1,1 --out " +
               tmp.path().string());
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("no data set named 'nope'"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("`fovea-client list` names them all"), std::string::npos) << r.err;
    r = client(server_arg(*s_server) + " --dataset ch3 --fovea 1,1,1 --out " +
               tmp.path().string());
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("no data set named 'ch3'; the closest: ch2"), std::string::npos) << r.err;
    r = client(server_arg(*s_server) + " --dataset ch2 --fovea 1,1 --out " + tmp.path().string());
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--fovea '1,1'"), std::string::npos) << r.err;
    r = client(server_arg(*s_server) + " --dataset ch2 --fovea 500,1,1 --out " +
               tmp.path().string());
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("not a voxel of the volume"), std::string::npos) << r.err;
    r = client(server_arg(*s_server) + " --dataset ch2 --fovea 1,1,1 --view az=10 --out " +
               tmp.path().string());
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--view 'az=10': az=DEG and el=DEG are both required"), std::string::npos)
        << r.err;
    r = client("replay " + (test_data_dir() / "replay" / "ch2-rate6.fvs").string() +
               " --view sideways --out " + tmp.path().string());
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--view 'sideways'"), std::string::npos) << r.err;
}

TEST_F(HeadlessClient, AWorldFoveaStreamsExactlyAsItsVoxel) {
    // ch2's affine is RAS mm; the server and the client resolve the point to the same voxel.
    const common::Volume ch2 = common::load_volume(require_dataset("ch2.nii.gz").string());
    const common::Vec3 mm = ch2.affine().apply({70, 130, 95});
    char mm_text[96];
    std::snprintf(mm_text, sizeof mm_text, "%.6f,%.6f,%.6f", mm[0] + 0.3, mm[1] - 0.2, mm[2]);
    TempDir tmp;
    const std::string common_args = " --dataset ch2 --until rate=4 --size 96 --emphasis on";
    const ClientRun by_mm = client(server_arg(*s_server) + common_args + " --fovea-mm " + mm_text +
                                   " --out " + (tmp / "mm").string());
    ASSERT_EQ(by_mm.code, 0) << by_mm.err;
    const ClientRun by_voxel = client(server_arg(*s_server) + common_args + " --fovea 70,130,95" +
                                      " --out " + (tmp / "voxel").string());
    ASSERT_EQ(by_voxel.code, 0) << by_voxel.err;
    // The same nodes in the same order, and the emphasis about the same fovea.
    EXPECT_EQ(slurp(tmp / "mm" / "final.png"), slurp(tmp / "voxel" / "final.png"));
    const auto a = nlohmann::json::parse(slurp(tmp / "mm" / "frames.json"));
    const auto b = nlohmann::json::parse(slurp(tmp / "voxel" / "frames.json"));
    EXPECT_EQ(a.back()["nodes"], b.back()["nodes"]);

    const ClientRun outside =
        client(server_arg(*s_server) + " --dataset ch2 --fovea-mm 0,-900,20 --out " +
               (tmp / "x").string());
    EXPECT_EQ(outside.code, 2) << "the server's refusal of the user's fovea: a usage error";
    EXPECT_NE(outside.err.find("outside the volume"), std::string::npos) << outside.err;
    const ClientRun both =
        client(server_arg(*s_server) + " --dataset ch2 --fovea 1,1,1 --fovea-mm 0,0,0 --out " +
               (tmp / "y").string());
    EXPECT_EQ(both.code, 2);
    EXPECT_NE(both.err.find("one of --fovea i,j,k or --fovea-mm x,y,z"), std::string::npos)
        << both.err;
}

TEST_F(HeadlessClient, WithoutAFoveaItOpensAtTheCentreAsFoveaViewDoesAndReplaysSo) {
    // ch2 is 181 x 217 x 181: its centre voxel, each index halved, is 90,108,90.
    TempDir tmp;
    const std::string opts = " --dataset ch2 --until rate=4 --cut rates --size 96 --emphasis on";
    const ClientRun centre = client(server_arg(*s_server) + opts + " --record " +
                                    (tmp / "c.fvs").string() + " --out " + (tmp / "c").string());
    ASSERT_EQ(centre.code, 0) << centre.err;
    const ClientRun named = client(server_arg(*s_server) + opts + " --fovea 90,108,90 --out " +
                                   (tmp / "n").string());
    ASSERT_EQ(named.code, 0) << named.err;
    EXPECT_EQ(slurp(tmp / "c" / "final.png"), slurp(tmp / "n" / "final.png"));
    const auto a = nlohmann::json::parse(slurp(tmp / "c" / "frames.json"));
    const auto b = nlohmann::json::parse(slurp(tmp / "n" / "frames.json"));
    EXPECT_EQ(a.back()["nodes"], b.back()["nodes"]);
    // The catalog the client asked for is in the recording; a replay passes over it and cuts
    // the same frames.
    const std::string bytes = slurp(tmp / "c.fvs");
    const std::vector<std::uint8_t> raw(bytes.begin(), bytes.end());
    proto::RecordingReader reader(raw);
    proto::RecordedFrame record;
    std::vector<proto::MessageType> first;
    while (first.size() < 4 && reader.next(record)) {
        proto::Message m;
        if (record.kind != proto::RecordKind::frame) continue;
        ASSERT_EQ(proto::decode_message(record.frame, m), proto::DecodeStatus::ok);
        first.push_back(proto::message_type(m));
    }
    EXPECT_EQ(first, (std::vector<proto::MessageType>{
                         proto::MessageType::hello, proto::MessageType::welcome,
                         proto::MessageType::list_datasets, proto::MessageType::dataset_list}));
    const ClientRun replay = client("replay " + (tmp / "c.fvs").string() +
                                    " --cut rates --size 96 --emphasis on --out " +
                                    (tmp / "r").string());
    ASSERT_EQ(replay.code, 0) << replay.err;
    EXPECT_EQ(cut_log(tmp / "c"), cut_log(tmp / "r"));
    EXPECT_EQ(slurp(tmp / "c" / "final.png"), slurp(tmp / "r" / "final.png"));
}

TEST_F(HeadlessClient, ALayoutWritesItsCanvasAndRefusesWhatItCannotDraw) {
    // --layout axial: the canvas is the axial slice of --slices, scaled up to fill the square
    // (nearest, centred), as fovea-view shows it.
    TempDir tmp;
    const ClientRun r = client(server_arg(*s_server) + " --dataset ch2 --fovea 90,108,90 "
                               "--until rate=4 --slices --layout axial --size 200 --out " +
                               tmp.path().string());
    ASSERT_EQ(r.code, 0) << r.err;
    const client::Image canvas = client::read_image(tmp / "final.png");
    const client::Image slice = client::read_image(tmp / "slice_axial_final.png");
    ASSERT_EQ(canvas.width, 200);
    ASSERT_EQ(canvas.height, 200);
    ASSERT_EQ(slice.width, 181);
    ASSERT_EQ(slice.height, 217);
    // Fitted by height, from the definitions: 217 rows onto 200 pixels, so 181 columns cover
    // ceil(181 · 200 / 217) = 167 pixels, centred from x = 16; each canvas pixel shows the
    // slice pixel under its centre, and the margins stay black.
    const double scale = 200.0 / 217;
    const int x0 = 16, shown = 167;
    for (int y = 0; y < 200; ++y) {
        for (int x = 0; x < 200; ++x) {
            const bool inside = x >= x0 && x < x0 + shown;
            const int sx = std::min(180, int((x - x0 + 0.5) / scale));
            const int sy = std::min(216, int((y + 0.5) / scale));
            for (int k = 0; k < 3; ++k) {
                const float want = inside ? slice.rgb[3 * (std::size_t(sy) * 181 + sx) + k] : 0.f;
                ASSERT_EQ(canvas.rgb[3 * (std::size_t(y) * 200 + x) + k], want) << x << "," << y;
            }
        }
    }
    ClientRun bad = client(server_arg(*s_server) + " --dataset ch2 --layout five --out " +
                           (tmp / "x").string());
    EXPECT_EQ(bad.code, 2);
    EXPECT_NE(bad.err.find("--layout 'five': expected 3d, four-up, axial, coronal or sagittal"),
              std::string::npos)
        << bad.err;
    bad = client(server_arg(*s_server) + " --dataset ch2 --layout four-up --annotate --out " +
                 (tmp / "y").string());
    EXPECT_EQ(bad.code, 2);
    EXPECT_NE(bad.err.find("--annotate draws on the 3-D picture"), std::string::npos) << bad.err;
}

TEST_F(HeadlessClient, ATurntableCirclesTheFinalVolumeAboutTheUpAxis) {
    TempDir tmp;
    const ClientRun r = client(server_arg(*s_server) +
                               " --dataset brainsmall --fovea 64,64,40 --until rate=4 --size 64 "
                               "--view az=20,el=10 --turntable 4 --out " +
                               tmp.path().string());
    ASSERT_EQ(r.code, 0) << r.err;
    for (const char* f : {"turn_000.png", "turn_001.png", "turn_002.png", "turn_003.png"}) {
        EXPECT_TRUE(fs::exists(tmp / f)) << f;
    }
    EXPECT_FALSE(fs::exists(tmp / "turn_004.png"));
    // Turn 0 is the view itself; a half turn shows the other side.
    EXPECT_EQ(slurp(tmp / "turn_000.png"), slurp(tmp / "final.png"));
    EXPECT_NE(slurp(tmp / "turn_002.png"), slurp(tmp / "final.png"));
    const auto frames = nlohmann::json::parse(slurp(tmp / "frames.json"));
    const auto& last = frames.back().at("view");
    EXPECT_EQ(frames.back()["file"], "turn_003.png");
    // Turn k looks along cos(a) d + sin(a) right, a = k · 360° / N: the eye circles toward
    // its right, so three quarters of a turn from az 20 looks along az 110.
    EXPECT_NEAR(last["az_deg"].get<double>(), 110, 1e-9);
}

TEST(Replay, RendersARecordingFromAnotherViewThanTheLiveRun) {
    TempDir tmp;
    const ClientRun r = client("replay " + (test_data_dir() / "replay" / "ch2-rate6.fvs").string() +
                               " --size 96 --view az=35,el=25 --out " + tmp.path().string());
    ASSERT_EQ(r.code, 0) << r.err;
    const auto frames = nlohmann::json::parse(slurp(tmp / "frames.json"));
    EXPECT_TRUE(frames.back()["oblique"].get<bool>());
    EXPECT_EQ(frames.back()["view"]["name"], "az=35,el=25");
    EXPECT_NE(slurp(tmp / "final.png"),
              slurp(test_data_dir() / "replay" / "ch2-rate6" / "final.png"));
}

TEST(HeadlessClientAlone, ADroppedConnectionStillWritesWhatArrived) {
    TempDir data, out;
    fs::create_symlink(require_dataset("ch2.nii.gz"), data / "ch2.nii.gz");
    ServerProcess server(FOVEA_SERVER_PATH, {"--data", data.path().string()});
    // The server goes away once the client has shown a first refining frame, however loaded
    // the machine: then something has arrived and much has not.
    std::thread killer([&] {
        const auto shown = [&] {
            for (const auto& e : fs::directory_iterator(out.path()))
                if (e.path().filename().string().rfind("frame_", 0) == 0) return true;
            return false;
        };
        for (int i = 0; i < 1200 && !shown(); ++i)
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        server.stop();
    });
    // 2 Mbit/s: ch2 takes about 11 s, so the server goes away mid-stream.
    const ClientRun r = client(server_arg(server) +
                               " --dataset ch2 --fovea 90,108,90 --bandwidth 2M "
                               "--every 200ms --out " +
                               out.path().string());
    killer.join();
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("rendered and wrote what was received"), std::string::npos) << r.err;
    EXPECT_TRUE(fs::exists(out / "final.png"));
    const auto frames = nlohmann::json::parse(slurp(out / "frames.json"));
    ASSERT_FALSE(frames.empty());
    EXPECT_GT(frames.back()["nodes"].get<std::uint64_t>(), 0u);
    EXPECT_LT(frames.back()["nodes"].get<std::uint64_t>(), 1035837u);
}

}  // namespace
}  // namespace fovea::test
