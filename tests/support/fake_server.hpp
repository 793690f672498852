#pragma once
// A one-connection fake fovea-server for the hostile-peer tests (issue 10): it speaks the
// handshake of PROTOCOL.md §3 with bytes written by hand, answers Open with whatever frames
// the test gives — including what our encoders never would — and then keeps the connection
// open until the client closes it.

#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <thread>
#include <vector>

#include "proto/node_codec.hpp"
#include "tests/support/hand_bytes.hpp"

namespace fovea::test {

inline bool read_exactly(int fd, std::uint8_t* p, std::size_t n) {
    while (n > 0) {
        const ssize_t got = ::recv(fd, p, n, 0);
        if (got <= 0) return false;
        p += got;
        n -= static_cast<std::size_t>(got);
    }
    return true;
}

/// Reads one frame's header and payload (§2); returns its type, 0 when the peer went away.
inline std::uint16_t read_frame(int fd) {
    std::uint8_t h[16];
    if (!read_exactly(fd, h, 16)) return 0;
    const std::uint32_t length = std::uint32_t(h[8]) | std::uint32_t(h[9]) << 8 |
                                 std::uint32_t(h[10]) << 16 | std::uint32_t(h[11]) << 24;
    std::vector<std::uint8_t> payload(std::min<std::uint32_t>(length, 1u << 20));
    if (length > payload.size() || !read_exactly(fd, payload.data(), length)) return 0;
    return static_cast<std::uint16_t>(h[6] | h[7] << 8);
}

inline void send_all(int fd, const std::vector<std::uint8_t>& bytes) {
    std::size_t at = 0;
    while (at < bytes.size()) {
        const ssize_t n = ::send(fd, bytes.data() + at, bytes.size() - at, MSG_NOSIGNAL);
        if (n <= 0) return;
        at += static_cast<std::size_t>(n);
    }
}

/// One-connection fake server on 127.0.0.1: answers Hello with a Welcome naming
/// `welcome_version` and Open with `after_open`, then keeps the connection open until the
/// client closes it.
class FakeServer {
  public:
    explicit FakeServer(std::vector<std::vector<std::uint8_t>> after_open,
                        std::uint16_t welcome_version = 1)
        : m_after_open(std::move(after_open)), m_welcome_version(welcome_version) {
        m_listener = ::socket(AF_INET, SOCK_STREAM, 0);
        sockaddr_in a{};
        a.sin_family = AF_INET;
        a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        a.sin_port = 0;
        EXPECT_EQ(::bind(m_listener, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
        EXPECT_EQ(::listen(m_listener, 1), 0);
        socklen_t len = sizeof a;
        ::getsockname(m_listener, reinterpret_cast<sockaddr*>(&a), &len);
        m_port = ntohs(a.sin_port);
        m_thread = std::thread([this] { serve(); });
    }
    ~FakeServer() {
        ::shutdown(m_listener, SHUT_RDWR);
        ::close(m_listener);
        m_thread.join();
    }
    std::uint16_t port() const { return m_port; }

  private:
    void serve() {
        const int fd = ::accept(m_listener, nullptr, nullptr);
        if (fd < 0) return;
        if (read_frame(fd) == 1) {  // Hello
            HandBytes welcome;
            welcome.u16(m_welcome_version).str("hostile").u32(16u << 20).u32(0);
            send_all(fd, hand_frame(2, welcome.data()));
            if (read_frame(fd) == 5) {  // Open
                for (const auto& frame : m_after_open) send_all(fd, frame);
            }
            while (read_frame(fd) != 0) {
            }
        }
        ::close(fd);
    }

    std::vector<std::vector<std::uint8_t>> m_after_open;
    std::uint16_t m_welcome_version;
    int m_listener = -1;
    std::uint16_t m_port = 0;
    std::thread m_thread;
};

/// Opened (§3.6) of a small, valid 8×8×8 u8 volume with L = 2 (2×2×2 approximation cells of
/// value `level0`): the stream a hostile server starts with before its bad NodeBatch.
inline std::vector<std::uint8_t> small_volume_opened(std::int32_t level0 = 100) {
    const std::vector<std::int32_t> cells(8, level0);
    const auto approximation = proto::encode_coefficients<std::int32_t>(cells);
    HandBytes m;
    m.u32(8).u32(8).u32(8).u32(8).u32(8).u32(8).u8(2);
    m.f64(1).f64(1).f64(1);
    for (double a : {1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0}) m.f64(a);
    m.u8(0).u8(0).f64(0).f64(255).u64(8 + 64);
    m.u32(static_cast<std::uint32_t>(approximation.size())).bytes(approximation);
    return hand_frame(6, m.data());
}

/// NodeBatch (§3.7) of one lossless node, details all `detail`.
inline std::vector<std::uint8_t> one_node_batch(const common::NodeKey& key,
                                                std::int32_t detail = 0) {
    const std::vector<common::NodeKey> keys{key};
    const std::vector<std::int32_t> details(7, detail);
    const auto block = proto::encode_node_block<std::int32_t>(keys, details);
    HandBytes m;
    m.u32(1).u32(0).u32(1).u8(0).f64(0);
    m.u32(static_cast<std::uint32_t>(block.size())).bytes(block);
    return hand_frame(7, m.data());
}

}  // namespace fovea::test
