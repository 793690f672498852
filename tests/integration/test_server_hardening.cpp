// No peer can exhaust, amplify or stall the server (issue 10). The peers here are written from
// proto/PROTOCOL.md by hand — raw bytes over a real TCP socket to a real fovea-server — so they
// share no code with the server's own encoders. Timeouts come in through the command line and
// are short; what the tests assert is closures, error codes, counters the server logs and its
// memory, never how long something took.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <fstream>
#include <iostream>
#include <optional>
#include <regex>
#include <thread>

#include "common/volume/phantom.hpp"
#include "common/volume/volume_io.hpp"
#include "tests/support/server_process.hpp"

namespace fovea::test {
namespace {

using namespace std::chrono_literals;
using Bytes = std::vector<std::uint8_t>;

// ---- PROTOCOL.md §1–§3, by hand --------------------------------------------------------------

std::uint32_t crc32(const Bytes& data) {  // §2: reflected 0xEDB88320, init and xor-out ~0
    std::uint32_t c = 0xFFFFFFFFu;
    for (std::uint8_t b : data) {
        c ^= b;
        for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return c ^ 0xFFFFFFFFu;
}

void put16(Bytes& b, std::uint16_t v) {
    for (int i = 0; i < 2; ++i) b.push_back(std::uint8_t(v >> (8 * i)));
}
void put32(Bytes& b, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) b.push_back(std::uint8_t(v >> (8 * i)));
}
void put64(Bytes& b, std::uint64_t v) {
    for (int i = 0; i < 8; ++i) b.push_back(std::uint8_t(v >> (8 * i)));
}
void put_f64(Bytes& b, double v) {
    std::uint64_t u;
    std::memcpy(&u, &v, 8);
    put64(b, u);
}
void put_str(Bytes& b, const std::string& s) {
    put16(b, std::uint16_t(s.size()));
    b.insert(b.end(), s.begin(), s.end());
}

Bytes frame(std::uint16_t type, const Bytes& payload = {}) {
    Bytes f{'F', 'V', 'E', 'A'};
    put16(f, 1);
    put16(f, type);
    put32(f, std::uint32_t(payload.size()));
    put32(f, payload.empty() ? 0 : crc32(payload));
    f.insert(f.end(), payload.begin(), payload.end());
    return f;
}

constexpr std::uint16_t hello_type = 1, list_type = 3, open_type = 5, batch_type = 7,
                        set_fovea_type = 8, done_type = 12, error_type = 13, set_limits_type = 16;
constexpr std::uint16_t code_bad_argument = 11, code_server_busy = 12, code_timeout = 13,
                        code_shutting_down = 15;

Bytes hello() {
    Bytes p;
    put16(p, 1);
    put16(p, 1);
    put_str(p, "hand-written peer");
    put_str(p, "");
    return frame(hello_type, p);
}

Bytes open_volume(const std::string& name, double i, double j, double k,
                  std::uint64_t bandwidth_bps = 0, double stop_rate = 0) {
    Bytes p;
    put_str(p, name);
    p.push_back(0);  // voxel index
    put_f64(p, i);
    put_f64(p, j);
    put_f64(p, k);
    put64(p, bandwidth_bps);
    put_f64(p, stop_rate);
    put_f64(p, 0);  // lossless
    return frame(open_type, p);
}

Bytes set_fovea(double i, double j, double k) {
    Bytes p{0};
    put_f64(p, i);
    put_f64(p, j);
    put_f64(p, k);
    return frame(set_fovea_type, p);
}

Bytes set_limits(std::uint64_t bandwidth_bps, double stop_rate) {
    Bytes p;
    put64(p, bandwidth_bps);
    put_f64(p, stop_rate);
    return frame(set_limits_type, p);
}

struct Frame {
    std::uint16_t type = 0;
    Bytes payload;
    std::uint16_t error_code() const { return std::uint16_t(payload[0] | payload[1] << 8); }
};

// A blocking loopback socket with a receive timeout.
class Peer {
  public:
    explicit Peer(std::uint16_t port, int receive_timeout_s = 20) {
        m_fd = ::socket(AF_INET, SOCK_STREAM, 0);
        sockaddr_in addr{};
        addr.sin_family = AF_INET;
        addr.sin_port = htons(port);
        addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        m_connected = ::connect(m_fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
        EXPECT_TRUE(m_connected);
        timeval tv{receive_timeout_s, 0};
        ::setsockopt(m_fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    }
    ~Peer() { ::close(m_fd); }
    Peer(const Peer&) = delete;
    Peer& operator=(const Peer&) = delete;

    /// False once the server has closed (EPIPE, reset) or the send timed out.
    bool send(const Bytes& bytes) { return send_errno(bytes) == 0; }
    /// 0 when all went; else errno: EAGAIN when the send timed out, EPIPE or ECONNRESET once the
    /// server has closed.
    int send_errno(const Bytes& bytes) {
        std::size_t done = 0;
        while (done < bytes.size()) {
            const ssize_t n = ::send(m_fd, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) return n < 0 ? errno : EPIPE;
            done += std::size_t(n);
        }
        return 0;
    }
    void set_send_timeout(std::chrono::milliseconds t) {
        timeval tv{time_t(t.count() / 1000), suseconds_t(t.count() % 1000 * 1000)};
        ::setsockopt(m_fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
    }
    /// The next frame, or nullopt when the connection ends (or the receive times out).
    std::optional<Frame> receive() {
        Bytes header;
        if (!read_exact(16, header)) return std::nullopt;
        Frame f;
        f.type = std::uint16_t(header[6] | header[7] << 8);
        const std::uint32_t n =
            header[8] | header[9] << 8 | header[10] << 16 | std::uint32_t(header[11]) << 24;
        if (!read_exact(n, f.payload)) return std::nullopt;
        return f;
    }
    /// Every byte up to and including Done (or an Error), as received.
    Bytes stream_to_done() {
        Bytes all;
        while (auto f = receive()) {
            all.insert(all.end(), m_last.begin(), m_last.end());
            if (f->type == done_type || f->type == error_type) break;
        }
        return all;
    }
    /// The first Error before the server closes, skipping other frames.
    std::optional<Frame> error_before_close() {
        while (auto f = receive()) {
            if (f->type == error_type) return f;
        }
        return std::nullopt;
    }

  private:
    bool read_exact(std::size_t n, Bytes& out) {
        out.resize(n);
        std::size_t got = 0;
        while (got < n) {
            const ssize_t r = ::recv(m_fd, out.data() + got, n - got, 0);
            if (r <= 0) return false;
            got += std::size_t(r);
        }
        if (n == 16) {
            m_last = out;
        } else {
            m_last.insert(m_last.end(), out.begin(), out.end());
        }
        return true;
    }
    int m_fd = -1;
    bool m_connected = false;
    Bytes m_last;  // the last frame's bytes, header and payload
};

// A data folder with one small volume, so servers start in a moment.
class SmallData {
  public:
    SmallData() {
        common::write_volume(
            common::make_phantom(common::parse_phantom_spec("phantom:shepp-logan:64")),
            m_dir / "sl64.nrrd");
    }
    std::string path() const { return m_dir.path().string(); }

  private:
    TempDir m_dir;
};

std::vector<std::string> args(const SmallData& data, std::vector<std::string> more) {
    std::vector<std::string> a{"--data", data.path()};
    a.insert(a.end(), more.begin(), more.end());
    return a;
}

// The stream a well-behaved client gets: Welcome, Opened, batches, Done, byte for byte.
Bytes good_stream(std::uint16_t port) {
    Peer p(port);
    p.send(hello());
    p.send(open_volume("sl64", 20, 30, 40));
    return p.stream_to_done();
}

long vm_rss_kb(pid_t pid) {
    std::ifstream in("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    while (std::getline(in, line)) {
        if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
    }
    return -1;
}

// How often `text` occurs in the server's log.
std::size_t log_count(ServerProcess& server, const std::string& text) {
    const std::string log = server.log();
    std::size_t n = 0;
    for (auto at = log.find(text); at != std::string::npos; at = log.find(text, at + 1)) ++n;
    return n;
}

// Waits (bounded) until the server has closed `n` sessions.
bool sessions_closed(ServerProcess& server, std::size_t n) {
    for (int i = 0; i < 300; ++i) {
        if (log_count(server, " closed after ") >= n) return true;
        std::this_thread::sleep_for(50ms);
    }
    return false;
}

// Waits (bounded) for `text` in the server's log.
bool log_shows(ServerProcess& server, const std::string& text) {
    for (int i = 0; i < 300; ++i) {
        if (server.log().find(text) != std::string::npos) return true;
        std::this_thread::sleep_for(50ms);
    }
    return false;
}

TEST(ServerHardening, AListDatasetsFloodThatNeverReadsIsCutOffAndBoundedInMemory) {
    SmallData data;
    ServerProcess server(FOVEA_SERVER_PATH,
                         args(data, {"--stall-timeout", "1", "--control-queue", "65536"}));
    const Bytes reference = good_stream(server.port());
    ASSERT_GT(reference.size(), 10000u);
    const long rss_before = vm_rss_kb(server.pid());
    ASSERT_GT(rss_before, 0);

    // Sends ListDatasets as fast as the socket takes them and never reads.
    std::atomic<bool> flood_closed{false};
    std::atomic<long> rss_peak{rss_before};
    std::atomic<std::uint64_t> requests{0};
    std::thread flood([&] {
        Peer p(server.port());
        p.set_send_timeout(200ms);
        ASSERT_TRUE(p.send(hello()));
        Bytes burst;
        for (int i = 0; i < 4096; ++i) {
            const Bytes f = frame(list_type);
            burst.insert(burst.end(), f.begin(), f.end());
        }
        const auto give_up = std::chrono::steady_clock::now() + 60s;
        while (std::chrono::steady_clock::now() < give_up) {
            const int error = p.send_errno(burst);
            if (error == EAGAIN || error == EWOULDBLOCK) continue;  // full; never read
            if (error != 0) {
                flood_closed = error == EPIPE || error == ECONNRESET;
                return;
            }
            requests += 4096;
            rss_peak = std::max(rss_peak.load(), vm_rss_kb(server.pid()));
        }
    });
    // Meanwhile good clients get exactly the stream they got before.
    for (int i = 0; i < 3; ++i) {
        EXPECT_EQ(good_stream(server.port()), reference) << "good client " << i;
        rss_peak = std::max(rss_peak.load(), vm_rss_kb(server.pid()));
    }
    flood.join();
    std::cout << "flood: " << requests << " ListDatasets sent; server VmRSS " << rss_before
              << " kB before, " << rss_peak << " kB at most\n";
    EXPECT_TRUE(flood_closed);
    EXPECT_TRUE(log_shows(server, "stall timeout")) << server.log();
    // Unbounded, the flood held about 33 bytes per request byte sent; bounded, the server stays
    // near where it was. Under ASan freed memory waits in its quarantine (256 MiB by default),
    // so RSS says less there; the queue's peak below is the bound in every build.
#if defined(__SANITIZE_ADDRESS__)
    constexpr long rss_allowance_kb = (64 + 256) * 1024;
#else
    constexpr long rss_allowance_kb = 64 * 1024;
#endif
    EXPECT_LT(rss_peak - rss_before, rss_allowance_kb) << requests << " requests sent; log:\n"
                                                       << server.log();
    // The reference, three good clients and the flood: the flood's close line is written.
    ASSERT_TRUE(sessions_closed(server, 5));
    const std::string log = server.log();
    // The flood's session (the one that paused reading) never queued past the hard cap:
    // 65536 + 4 MiB with --control-queue 65536.
    std::smatch peak;
    ASSERT_TRUE(std::regex_search(
        log, peak, std::regex(R"(control queue peak ([0-9]+) bytes, reading paused [1-9])")))
        << log;
    EXPECT_LE(std::stoull(peak[1]), 65536u + (4u << 20));
    EXPECT_TRUE(server.running());
}

TEST(ServerHardening, ASetFoveaFloodIsCoalescedAndGoodClientsAreUnaffected) {
    SmallData data;
    ServerProcess server(FOVEA_SERVER_PATH, args(data, {}));
    const Bytes reference = good_stream(server.port());
    std::thread good([&] {
        for (int i = 0; i < 3; ++i) EXPECT_EQ(good_stream(server.port()), reference);
    });
    {
        Peer p(server.port());
        p.send(hello());
        p.send(open_volume("sl64", 1, 2, 3));
        Bytes flood;
        for (int i = 0; i < 5000; ++i) {
            const Bytes f = set_fovea(i % 64, (7 * i) % 64, (13 * i) % 64);
            flood.insert(flood.end(), f.begin(), f.end());
        }
        // ListDatasets last: its answer means the server has handled every SetFovea before it.
        const Bytes marker = frame(list_type);
        flood.insert(flood.end(), marker.begin(), marker.end());
        ASSERT_TRUE(p.send(flood));
        std::optional<Frame> f;
        while ((f = p.receive()) && f->type != 4) ASSERT_NE(f->type, error_type);
        ASSERT_TRUE(f);
    }
    good.join();
    ASSERT_TRUE(log_shows(server, "5000 fovea moves"));
    const std::regex line("5000 fovea moves \\(([0-9]+) applied\\)");
    std::smatch m;
    const std::string log = server.log();
    ASSERT_TRUE(std::regex_search(log, m, line)) << log;
    // One re-aim per batch at most, not one per message.
    EXPECT_LT(std::stoul(m[1]), 500u) << log;
}

TEST(ServerHardening, LowPacesAreRefusedAndDribblersDoNotHoldSlots) {
    SmallData data;
    ServerProcess server(FOVEA_SERVER_PATH,
                         args(data, {"--max-clients", "4", "--frame-timeout", "1", "--idle-timeout",
                                     "1", "--hello-timeout", "1"}));
    // Four sockets asking 1 bit/s: refused at Open, so they hold no slot.
    for (int i = 0; i < 4; ++i) {
        Peer p(server.port());
        p.send(hello());
        p.send(open_volume("sl64", 1, 1, 1, /*bandwidth_bps=*/1));
        const auto e = p.error_before_close();
        ASSERT_TRUE(e);
        EXPECT_EQ(e->error_code(), code_bad_argument);
    }
    {
        // SetLimits asking it later is refused the same way.
        Peer p(server.port());
        p.send(hello());
        p.send(open_volume("sl64", 1, 1, 1, 0, 1));
        p.send(set_limits(1, 0));
        const auto e = p.error_before_close();
        ASSERT_TRUE(e);
        EXPECT_EQ(e->error_code(), code_bad_argument);
    }
    ASSERT_TRUE(sessions_closed(server, 5));
    // Four dribblers, one byte every 200 ms after Hello: the frame deadline ends each.
    std::vector<std::unique_ptr<Peer>> dribblers;
    for (int i = 0; i < 4; ++i) {
        dribblers.push_back(std::make_unique<Peer>(server.port()));
        dribblers.back()->send(hello());
    }
    std::atomic<bool> stop{false};
    std::thread dribble([&] {
        const Bytes f = set_limits(0, 0);
        for (std::size_t b = 0; b < f.size() && !stop; ++b) {
            for (auto& d : dribblers) d->send({f[b]});
            std::this_thread::sleep_for(200ms);
        }
    });
    for (auto& d : dribblers) {
        const auto e = d->error_before_close();
        ASSERT_TRUE(e);
        EXPECT_EQ(e->error_code(), code_timeout);
    }
    stop = true;
    dribble.join();
    // The slots are free again.
    ASSERT_TRUE(sessions_closed(server, 9));
    Peer good(server.port());
    good.send(hello());
    const auto w = good.receive();
    ASSERT_TRUE(w);
    EXPECT_EQ(w->type, 2) << "expected Welcome; log:\n" << server.log();
}

TEST(ServerHardening, SessionsPerAddressAreCapped) {
    SmallData data;
    ServerProcess server(FOVEA_SERVER_PATH, args(data, {"--max-per-address", "2"}));
    auto a = std::make_unique<Peer>(server.port());
    Peer b(server.port());
    for (Peer* p : {a.get(), &b}) {
        p->send(hello());
        const auto w = p->receive();
        ASSERT_TRUE(w);
        EXPECT_EQ(w->type, 2);
    }
    {
        Peer c(server.port());
        c.send(hello());
        const auto e = c.error_before_close();
        ASSERT_TRUE(e);
        EXPECT_EQ(e->error_code(), code_server_busy);
    }
    // One leaves; then there is room for one more.
    a.reset();
    ASSERT_TRUE(sessions_closed(server, 2));
    bool welcomed = false;
    for (int i = 0; i < 50 && !welcomed; ++i) {
        Peer d(server.port());
        d.send(hello());
        const auto f = d.receive();
        welcomed = f && f->type == 2;
        if (!welcomed) std::this_thread::sleep_for(100ms);
    }
    EXPECT_TRUE(welcomed);
}

TEST(ServerHardening, SigtermReachesASessionWaitingInThePacingTimer) {
    SmallData data;
    // 100 bit/s: the first batch waits tens of seconds for its tokens.
    ServerProcess server(FOVEA_SERVER_PATH, args(data, {"--bandwidth", "100"}));
    Peer p(server.port());
    p.send(hello());
    p.send(open_volume("sl64", 1, 1, 1));
    std::optional<Frame> f = p.receive();  // Welcome
    ASSERT_TRUE(f);
    f = p.receive();  // Opened
    ASSERT_TRUE(f);
    EXPECT_EQ(f->type, 6);
    EXPECT_EQ(server.stop(), 0) << server.log();
    const auto e = p.error_before_close();
    ASSERT_TRUE(e) << server.log();
    EXPECT_EQ(e->error_code(), code_shutting_down);
}

}  // namespace
}  // namespace fovea::test
