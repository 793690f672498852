// fovea-server as a real child process on loopback, driven by the client connection (issue 3).

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fstream>
#include <map>
#include <set>
#include <thread>

#include "common/foveal/fovea.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/volume/phantom.hpp"
#include "common/volume/volume_io.hpp"
#include "common/wavelet/wavelet_volume.hpp"
#include "tests/integration/stream_helpers.hpp"
#include "tests/support/server_process.hpp"

namespace fovea::test {
namespace {

using common::Position3;
using common::Volume;

// A data folder with the real data sets (linked) and small written volumes of every type.
class DataFolder {
  public:
    DataFolder() {
        namespace fs = std::filesystem;
        for (const char* f : {"ch2.nii.gz", "brainsmall.den"}) {
            fs::create_symlink(require_dataset(f), m_dir / f);
        }
        common::write_volume(
            common::make_phantom(common::parse_phantom_spec("phantom:shepp-logan:64")),
            m_dir / "sl64.nrrd");
        common::write_volume(random_volume({37, 29, 23}, common::ScalarType::f32, 3),
                             m_dir / "noise-f32.nrrd");
        common::write_volume(random_volume({30, 31, 17}, common::ScalarType::i16, 4),
                             m_dir / "noise-i16.nii");
        common::write_volume(random_volume({25, 19, 40}, common::ScalarType::u16, 5),
                             m_dir / "noise-u16.nhdr");
        std::ofstream(m_dir / "notes.txt") << "not a volume\n";
    }
    std::filesystem::path path() const { return m_dir.path(); }
    Volume load(const std::string& file) const {
        return common::load_volume((m_dir / file).string());
    }

  private:
    TempDir m_dir;
};

class Streaming : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        s_data = new DataFolder();
        s_cache = new TempDir();
        // 32 concurrent clients from one address: above the default --max-per-address.
        s_server = new ServerProcess(FOVEA_SERVER_PATH,
                                     {"--data", s_data->path().string(), "--cache",
                                      s_cache->path().string(), "--max-per-address", "64"});
    }
    static void TearDownTestSuite() {
        delete s_server;
        delete s_cache;
        delete s_data;
    }
    static DataFolder* s_data;
    static TempDir* s_cache;
    static ServerProcess* s_server;
};
DataFolder* Streaming::s_data = nullptr;
TempDir* Streaming::s_cache = nullptr;
ServerProcess* Streaming::s_server = nullptr;

void expect_parents_first(const std::vector<common::NodeKey>& order) {
    std::map<std::tuple<int, std::int64_t, std::int64_t, std::int64_t>, std::size_t> at;
    for (std::size_t i = 0; i < order.size(); ++i) {
        const auto& k = order[i];
        ASSERT_TRUE(
            at.emplace(std::tuple{k.level, k.position[0], k.position[1], k.position[2]}, i).second)
            << "node arrived twice";
    }
    for (std::size_t i = 0; i < order.size(); ++i) {
        const auto& k = order[i];
        if (k.level == 0) continue;
        const auto parent =
            at.find({k.level - 1, k.position[0] / 2, k.position[1] / 2, k.position[2] / 2});
        ASSERT_NE(parent, at.end()) << "a node arrived without its parent";
        ASSERT_LT(parent->second, i) << "a node arrived before its parent";
    }
}

TEST_F(Streaming, ListsTheDataSetsWithTheirFacts) {
    auto c = connect_and_hello(s_server->port());
    expect_message<proto::Welcome>(*c);
    c->send(proto::ListDatasets{});
    const auto list = expect_message<proto::DatasetList>(*c);
    std::map<std::string, proto::DatasetInfo> by_name;
    for (const auto& d : list.datasets) by_name[d.name] = d;
    ASSERT_EQ(by_name.size(), 6u) << "notes.txt is not a data set";
    EXPECT_EQ(by_name["ch2"].dims, (common::Dims3{181, 217, 181}));
    EXPECT_EQ(by_name["ch2"].levels, 4);
    EXPECT_EQ(by_name["ch2"].value_max, 254);
    EXPECT_EQ(by_name["brainsmall"].dims, (common::Dims3{128, 128, 84}));
    EXPECT_EQ(by_name["noise-f32"].type, common::ScalarType::f32);
}

TEST_F(Streaming, StreamsCh2ToCompletionAndReconstructsItExactly) {
    auto c = connect_and_hello(s_server->port());
    auto r = stream_dataset(*c, open_request("ch2", {90, 108, 90}));
    EXPECT_EQ(r.store.node_count(), r.store.opened().total_nodes);
    EXPECT_EQ(r.done.nodes_sent, r.store.opened().total_nodes);
    expect_parents_first(r.order);
    EXPECT_EQ(r.store.foveated_volume(), s_data->load("ch2.nii.gz"));
    // A version-2 client gets every batch in the modelled encoding (PROTOCOL.md §4.5).
    EXPECT_EQ(r.modelled_batches, r.batches);
}

TEST_F(Streaming, AVersionOneClientGetsZstdBlocksAndTheSameVolumeInMoreBytes) {
    auto v2 = connect_and_hello(s_server->port());
    auto modelled = stream_dataset(*v2, open_request("ch2", {90, 108, 90}));
    auto v1 = client::Connection::connect("127.0.0.1", s_server->port(), 5s);
    v1->send(proto::Hello{1, 1, "version-1 client", ""});
    auto zstd_blocks = stream_dataset(*v1, open_request("ch2", {90, 108, 90}));
    EXPECT_EQ(zstd_blocks.modelled_batches, 0u);
    EXPECT_EQ(zstd_blocks.order, modelled.order);
    EXPECT_EQ(zstd_blocks.store.foveated_volume(), s_data->load("ch2.nii.gz"));
    // The whole of ch2: the modelled stream is at least 10 % smaller (bench_bytes has the
    // figures).
    EXPECT_LT(double(v2->bytes_received()), 0.9 * double(v1->bytes_received()));
}

TEST_F(Streaming, EveryScalarTypeStreamsExactly) {
    for (const char* file : {"noise-f32.nrrd", "noise-i16.nii", "noise-u16.nhdr", "sl64.nrrd"}) {
        auto c = connect_and_hello(s_server->port());
        const std::string name = common::dataset_name(file);
        auto r = stream_dataset(*c, open_request(name, {3, 4, 5}));
        EXPECT_TRUE(volumes_match(r.store.foveated_volume(), s_data->load(file))) << file;
    }
}

TEST_F(Streaming, FoveaMoveMidStreamNeverRepeatsAndStillCompletesExactly) {
    auto c = connect_and_hello(s_server->port());
    auto r = stream_dataset(
        *c, open_request("brainsmall", {10, 10, 10}), [](std::size_t i, client::Connection& conn) {
            if (i == 3) {
                conn.send(proto::SetFovea{{proto::FoveaKind::voxel, {120, 100, 70}}});
            }
        });
    EXPECT_GT(r.batches, 10u);
    expect_parents_first(r.order);
    EXPECT_EQ(r.store.foveated_volume(), s_data->load("brainsmall.den"));
}

TEST_F(Streaming, StopRateGivesExactlyTheRateRVolume) {
    const Position3 voxel{60, 120, 90};
    auto c = connect_and_hello(s_server->port());
    auto r = stream_dataset(*c, open_request("ch2", voxel, 3));
    // Independently: the brute-force rate-3 set from a fresh transform.
    const Volume ch2 = s_data->load("ch2.nii.gz");
    const auto wv = common::WaveletVolume<std::int32_t>::forward(ch2);
    const auto grid = common::volume_level_grid(wv.layout());
    common::NodeSet<std::int32_t> set;
    for (int l = 0; l < grid.levels(); ++l)
        for (std::int64_t z = 0; z < grid.counts[l][2]; ++z)
            for (std::int64_t y = 0; y < grid.counts[l][1]; ++y)
                for (std::int64_t x = 0; x < grid.counts[l][0]; ++x)
                    if (common::effective_foveal_distance(grid, l, {x, y, z},
                                                          common::fovea_from_voxel(voxel)) < 3)
                        set.insert({l, {x, y, z}}, wv.node({l, {x, y, z}}));
    EXPECT_EQ(r.store.node_count(), set.size());
    EXPECT_EQ(r.done.complete_rate, 3u);
    EXPECT_EQ(r.store.foveated_volume(),
              common::reconstruct_volume<std::int32_t>(wv.header(), wv.approximation(), set));
}

TEST_F(Streaming, SetLimitsRaisesTheStopRateWithoutResending) {
    auto c = connect_and_hello(s_server->port());
    auto r = stream_dataset(*c, open_request("brainsmall", {64, 64, 40}, 2));
    EXPECT_EQ(r.done.complete_rate, 2u);
    c->send(proto::SetLimits{0, 4});
    while (true) {
        proto::Message m = c->receive(30s);
        if (auto* done = std::get_if<proto::Done>(&m)) {
            EXPECT_EQ(done->complete_rate, 4u);
            break;
        }
        r.store.apply(std::get<proto::NodeBatch>(m));  // throws on a node sent twice
    }
    const auto wv = common::WaveletVolume<std::int32_t>::forward(s_data->load("brainsmall.den"));
    EXPECT_EQ(r.store.node_count(), rate_set(wv, {64, 64, 40}, 4).size());
}

TEST_F(Streaming, ThirtyTwoConcurrentClientsAllCompleteExactly) {
    const std::vector<std::pair<std::string, std::string>> sets = {{"brainsmall", "brainsmall.den"},
                                                                   {"sl64", "sl64.nrrd"},
                                                                   {"noise-f32", "noise-f32.nrrd"},
                                                                   {"noise-i16", "noise-i16.nii"},
                                                                   {"noise-u16", "noise-u16.nhdr"}};
    std::map<std::string, Volume> expected;
    for (const auto& [name, file] : sets) expected[name] = s_data->load(file);
    std::vector<std::thread> clients;
    std::vector<std::string> failures(32);
    for (int i = 0; i < 32; ++i) {
        clients.emplace_back([&, i] {
            try {
                const auto& [name, file] = sets[i % sets.size()];
                const auto& d = expected[name].dims();
                auto c = connect_and_hello(s_server->port());
                auto r = stream_dataset(
                    *c, open_request(name, {(i * 7) % d[0], (i * 5) % d[1], (i * 3) % d[2]}));
                if (!volumes_match(r.store.foveated_volume(), expected[name])) {
                    failures[i] = "client " + std::to_string(i) + " on " + name + ": not exact";
                }
            } catch (const std::exception& e) {
                failures[i] = "client " + std::to_string(i) + ": " + e.what();
            }
        });
    }
    for (auto& t : clients) t.join();
    for (const auto& f : failures) EXPECT_EQ(f, "");
}

// A plain socket, to send what no well-behaved client would.
class RawPeer {
  public:
    explicit RawPeer(std::uint16_t port) {
        m_fd = ::socket(AF_INET, SOCK_STREAM, 0);
        sockaddr_in addr{};
        addr.sin_family = AF_INET;
        addr.sin_port = htons(port);
        addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        EXPECT_EQ(::connect(m_fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
        timeval tv{10, 0};
        ::setsockopt(m_fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    }
    ~RawPeer() { ::close(m_fd); }
    void send(const std::vector<std::uint8_t>& bytes) {
        ASSERT_EQ(::send(m_fd, bytes.data(), bytes.size(), MSG_NOSIGNAL), ssize_t(bytes.size()));
    }
    // Everything the server sends until it closes (or 10 s pass).
    std::vector<std::uint8_t> read_until_closed() {
        std::vector<std::uint8_t> all;
        std::uint8_t buf[4096];
        while (true) {
            const ssize_t n = ::recv(m_fd, buf, sizeof buf, 0);
            if (n <= 0) break;
            all.insert(all.end(), buf, buf + n);
        }
        return all;
    }

  private:
    int m_fd = -1;
};

// The first Error among the frames in `bytes`, or nullopt.
std::optional<proto::Error> first_error(const std::vector<std::uint8_t>& bytes) {
    proto::FrameDecoder decoder;
    decoder.feed(bytes);
    proto::Frame frame;
    while (decoder.next(frame) == proto::DecodeStatus::ok) {
        proto::Message m;
        if (proto::decode_message(frame, m) == proto::DecodeStatus::ok) {
            if (auto* e = std::get_if<proto::Error>(&m)) return *e;
        }
    }
    return std::nullopt;
}

std::vector<std::uint8_t> hello_frame() {
    std::vector<std::uint8_t> f;
    proto::append_message(f, proto::Hello{1, 1, "raw", ""});
    return f;
}

TEST_F(Streaming, BadPeersGetAnErrorAndOthersAreUnaffected) {
    // A well-behaved client streams ch2 while the bad peers come and go.
    std::string good_result = "not finished";
    std::thread good([&] {
        try {
            auto c = connect_and_hello(s_server->port());
            auto r = stream_dataset(*c, open_request("ch2", {100, 80, 60}));
            good_result =
                r.store.foveated_volume() == s_data->load("ch2.nii.gz") ? "exact" : "not exact";
        } catch (const std::exception& e) {
            good_result = e.what();
        }
    });
    {
        RawPeer garbage(s_server->port());
        garbage.send({'G', 'E', 'T', ' ', '/',  ' ',  'H',  'T',  'T', 'P',
                      '/', '1', '.', '1', '\r', '\n', '\r', '\n', 0,   0});
        const auto e = first_error(garbage.read_until_closed());
        ASSERT_TRUE(e);
        EXPECT_EQ(e->code, proto::ErrorCode::malformed_frame);
    }
    {
        RawPeer huge(s_server->port());
        std::vector<std::uint8_t> header{'F',  'V',  'E',  'A',  1, 0, 1, 0,
                                         0xff, 0xff, 0xff, 0x7f, 0, 0, 0, 0};
        huge.send(header);
        const auto e = first_error(huge.read_until_closed());
        ASSERT_TRUE(e);
        EXPECT_EQ(e->code, proto::ErrorCode::frame_too_large);
    }
    {
        RawPeer unknown(s_server->port());
        std::vector<std::uint8_t> frame;
        proto::append_frame(frame, static_cast<proto::MessageType>(999), {});
        unknown.send(frame);
        const auto e = first_error(unknown.read_until_closed());
        ASSERT_TRUE(e);
        EXPECT_EQ(e->code, proto::ErrorCode::unknown_message);
    }
    {
        RawPeer early(s_server->port());
        std::vector<std::uint8_t> frame;
        proto::append_message(frame, open_request("ch2", {1, 1, 1}));
        early.send(frame);
        const auto e = first_error(early.read_until_closed());
        ASSERT_TRUE(e);
        EXPECT_EQ(e->code, proto::ErrorCode::unexpected_message);
    }
    {
        // Stops mid-frame and hangs up: the server just ends that session.
        RawPeer half(s_server->port());
        auto f = hello_frame();
        f.resize(f.size() - 3);
        half.send(f);
    }
    good.join();
    EXPECT_EQ(good_result, "exact");
    EXPECT_TRUE(s_server->running());
    // And the server still serves.
    auto c = connect_and_hello(s_server->port());
    EXPECT_NO_THROW(stream_dataset(*c, open_request("sl64", {1, 2, 3})));
}

TEST_F(Streaming, PathTraversalAndUnknownNamesAreRefused) {
    const std::vector<std::pair<std::string, proto::ErrorCode>> cases = {
        {"../ch2", proto::ErrorCode::invalid_name},
        {"..", proto::ErrorCode::invalid_name},
        {"/etc/passwd", proto::ErrorCode::invalid_name},
        {"sub/ch2", proto::ErrorCode::invalid_name},
        {"ch2.nii.gz", proto::ErrorCode::unknown_dataset},
        {"notes", proto::ErrorCode::unknown_dataset},
        {"nope", proto::ErrorCode::unknown_dataset}};
    for (const auto& [name, code] : cases) {
        auto c = connect_and_hello(s_server->port());
        expect_message<proto::Welcome>(*c);
        c->send(open_request(name, {0, 0, 0}));
        const proto::Message m = c->receive(10s);
        ASSERT_TRUE(std::holds_alternative<proto::Error>(m)) << name;
        EXPECT_EQ(std::get<proto::Error>(m).code, code) << name;
    }
}

TEST_F(Streaming, AFoveaOutsideTheVolumeIsRefused) {
    auto c = connect_and_hello(s_server->port());
    expect_message<proto::Welcome>(*c);
    c->send(open_request("ch2", {181, 0, 0}));
    const proto::Message m = c->receive(10s);
    ASSERT_TRUE(std::holds_alternative<proto::Error>(m));
    EXPECT_EQ(std::get<proto::Error>(m).code, proto::ErrorCode::bad_fovea);
    EXPECT_NE(std::get<proto::Error>(m).sentence.find("181x217x181"), std::string::npos);
}

TEST_F(Streaming, PauseStopsTheStreamAndResumeFinishesIt) {
    auto c = connect_and_hello(s_server->port());
    expect_message<proto::Welcome>(*c);
    // Paced, so the stream lasts seconds and a Pause sent after three batches stops it midway
    // however loaded the machine is; how much was in flight then is the kernel's business.
    auto open = open_request("ch2", {90, 100, 90});
    open.bandwidth_bps = 20'000'000;
    c->send(open);
    client::CoefficientStore store;
    store.open(expect_message<proto::Opened>(*c));
    for (int i = 0; i < 3; ++i) store.apply(expect_message<proto::NodeBatch>(*c));
    c->send(proto::Pause{});
    // Whatever was in flight arrives; then nothing for 1.5 s, and the stream is unfinished.
    std::size_t after_pause = 0;
    try {
        while (true) {
            proto::Message m = c->receive(1500ms);
            store.apply(std::get<proto::NodeBatch>(m));
            ++after_pause;
        }
    } catch (const client::NetError&) {
    }
    EXPECT_LT(store.node_count(), store.opened().total_nodes / 2)
        << after_pause << " batches after Pause";
    c->send(proto::Resume{});
    while (true) {
        proto::Message m = c->receive(30s);
        if (std::holds_alternative<proto::Done>(m)) break;
        store.apply(std::get<proto::NodeBatch>(m));
    }
    EXPECT_EQ(store.foveated_volume(), s_data->load("ch2.nii.gz"));
}

TEST_F(Streaming, QuantizedModeIsLossyButCloseAndSmaller) {
    auto lossless = connect_and_hello(s_server->port());
    auto exact = stream_dataset(*lossless, open_request("brainsmall", {64, 64, 40}));
    const auto exact_bytes = lossless->bytes_received();
    auto c = connect_and_hello(s_server->port());
    auto open = open_request("brainsmall", {64, 64, 40});
    open.quantization_step = 8;
    auto r = stream_dataset(*c, open);
    EXPECT_EQ(r.modelled_batches, r.batches);  // quantized, through the models
    const Volume original = s_data->load("brainsmall.den");
    const Volume lossy = r.store.foveated_volume();
    double total = 0;
    for (std::int64_t i = 0; i < original.voxel_count(); ++i) {
        total += std::abs(double(original.samples<std::uint8_t>()[i]) -
                          double(lossy.samples<std::uint8_t>()[i]));
    }
    EXPECT_NE(lossy, original);
    EXPECT_LT(total / double(original.voxel_count()), 4.0);
    EXPECT_LT(c->bytes_received(), exact_bytes);
}

TEST_F(Streaming, ABandwidthCapPacesTheStream) {
    auto c = connect_and_hello(s_server->port());
    auto open = open_request("brainsmall", {64, 64, 40});
    open.bandwidth_bps = 8'000'000;  // 1 MB/s
    const auto t0 = std::chrono::steady_clock::now();
    auto r = stream_dataset(*c, open);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // A lower bound only: the cap can make a stream slower, never faster.
    const double bytes = double(c->bytes_received());
    EXPECT_GE(seconds, 0.8 * (bytes - 100000) / 1e6);
    EXPECT_GT(r.batches, 20u) << "a capped stream comes in small batches";
}

TEST_F(Streaming, ASecondStartMapsTheCacheInsteadOfTransformingAgain) {
    ServerProcess second(FOVEA_SERVER_PATH,
                         {"--data", s_data->path().string(), "--cache", s_cache->path().string()});
    EXPECT_NE(second.log().find("cache: ch2 mapped from"), std::string::npos) << second.log();
    EXPECT_EQ(second.log().find("preprocessing ch2"), std::string::npos) << second.log();
    auto c = connect_and_hello(second.port());
    auto r = stream_dataset(*c, open_request("sl64", {30, 30, 30}));
    EXPECT_EQ(r.store.foveated_volume(), s_data->load("sl64.nrrd"));
    EXPECT_EQ(second.stop(), 0);
}

TEST(ServerProcessOptions, WithoutDataItServesThePhantoms) {
    ServerProcess server(FOVEA_SERVER_PATH, {});
    auto c = connect_and_hello(server.port());
    auto r = stream_dataset(*c, open_request("marschner-lobb", {64, 64, 64}, 2));
    EXPECT_EQ(r.done.complete_rate, 2u);
    EXPECT_EQ(server.stop(), 0);
}

TEST(ServerProcessOptions, ATokenFileRequiresTheToken) {
    TempDir tmp;
    std::ofstream(tmp / "token") << "s3cret\n";
    // Over plain TCP a token needs the server's consent (PROTOCOL.md §1.5; test_tls has TLS).
    ServerProcess server(FOVEA_SERVER_PATH,
                         {"--token-file", (tmp / "token").string(), "--allow-plaintext-token"});
    {
        auto c = connect_and_hello(server.port(), "wrong");
        const proto::Message m = c->receive(10s);
        ASSERT_TRUE(std::holds_alternative<proto::Error>(m));
        EXPECT_EQ(std::get<proto::Error>(m).code, proto::ErrorCode::unauthorized);
    }
    auto c = connect_and_hello(server.port(), "s3cret");
    EXPECT_NO_THROW(expect_message<proto::Welcome>(*c));
}

TEST(ServerProcessOptions, MaxClientsTurnsAwayTheExtraClient) {
    ServerProcess server(FOVEA_SERVER_PATH, {"--max-clients", "1"});
    auto first = connect_and_hello(server.port());
    expect_message<proto::Welcome>(*first);
    auto second = connect_and_hello(server.port());
    const proto::Message m = second->receive(10s);
    ASSERT_TRUE(std::holds_alternative<proto::Error>(m));
    EXPECT_EQ(std::get<proto::Error>(m).code, proto::ErrorCode::server_busy);
}

TEST(ServerProcessOptions, AnIdleClientTimesOutAndAStalledOneIsDropped) {
    // Noise does not compress, so its stream is far larger than the socket buffers.
    TempDir data;
    common::write_volume(random_volume({256, 256, 256}, common::ScalarType::u8, 9),
                         data / "noise.nrrd");
    ServerProcess server(FOVEA_SERVER_PATH, {"--data", data.path().string(), "--idle-timeout", "1",
                                             "--stall-timeout", "1"});
    auto idle = connect_and_hello(server.port());
    expect_message<proto::Welcome>(*idle);
    const proto::Message m = idle->receive(20s);
    ASSERT_TRUE(std::holds_alternative<proto::Error>(m));
    EXPECT_EQ(std::get<proto::Error>(m).code, proto::ErrorCode::timeout);

    // A client that opens a big stream and never reads: the server's write stalls, and it
    // drops the session instead of buffering for it.
    auto stalled = connect_and_hello(server.port());
    expect_message<proto::Welcome>(*stalled);
    stalled->send(open_request("noise", {128, 128, 128}));
    for (int i = 0; i < 100 && server.log().find("stall timeout") == std::string::npos; ++i) {
        std::this_thread::sleep_for(100ms);
    }
    EXPECT_NE(server.log().find("stall timeout"), std::string::npos) << server.log();
    EXPECT_TRUE(server.running());
}

TEST(ServerProcessOptions, SigtermShutsDownCleanlyAndTellsTheClients) {
    ServerProcess server(FOVEA_SERVER_PATH, {});
    auto c = connect_and_hello(server.port());
    expect_message<proto::Welcome>(*c);
    EXPECT_EQ(server.stop(), 0);
    const proto::Message m = c->receive(10s);
    ASSERT_TRUE(std::holds_alternative<proto::Error>(m));
    EXPECT_EQ(std::get<proto::Error>(m).code, proto::ErrorCode::shutting_down);
    EXPECT_NE(server.log().find("shutting down"), std::string::npos);
}

}  // namespace
}  // namespace fovea::test
