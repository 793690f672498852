#pragma once
// One session's byte stream, plain TCP or TLS (issue 10). The session reads, writes and
// closes through this class alone, so its message handling, limits and timeouts are one code
// path for both; only the handshake (a no-op over plain TCP) differs. The bytes inside TLS
// are the frames of PROTOCOL.md §2 unchanged.

// Boost 1.74's awaitable.hpp uses std::exchange without including <utility>; keep it first.
#include <utility>
// clang-format off: the order above matters
#include <boost/asio.hpp>
#include <boost/asio/ssl.hpp>
// clang-format on
#include <memory>
#include <optional>
#include <string>

namespace fovea::server {

/// A server's TLS context from a PEM certificate chain and its private key. Throws
/// common::UsageError naming the flag and file that cannot be read, does not parse, or (the
/// key) does not match the certificate.
std::shared_ptr<boost::asio::ssl::context> make_server_tls_context(const std::string& cert_file,
                                                                   const std::string& key_file);

/// An accepted connection, plain or TLS. Not movable: the TLS layer refers to the socket.
/// Thread safety: use it from the socket's strand only, one read and one write at a time.
class SessionStream {
  public:
    /// Plain TCP when `tls` is null, else TLS with that context (shared, so it outlives
    /// every session).
    SessionStream(boost::asio::ip::tcp::socket socket,
                  std::shared_ptr<boost::asio::ssl::context> tls);
    SessionStream(const SessionStream&) = delete;
    SessionStream& operator=(const SessionStream&) = delete;

    boost::asio::ip::tcp::socket::executor_type get_executor() { return m_socket.get_executor(); }
    bool is_tls() const { return m_tls.has_value(); }
    /// The TCP socket underneath (for addresses and options).
    boost::asio::ip::tcp::socket& socket() { return m_socket; }

    /// The TLS server handshake; returns at once over plain TCP. Throws
    /// boost::system::system_error when it fails.
    boost::asio::awaitable<void> handshake();
    /// Some bytes into `buffer`; throws boost::system::system_error at EOF or on an error.
    boost::asio::awaitable<std::size_t> read_some(boost::asio::mutable_buffer buffer);
    /// All of `buffer`; throws boost::system::system_error on an error.
    boost::asio::awaitable<void> write(boost::asio::const_buffer buffer);
    /// Closes the connection at once (no TLS close_notify: frames delimit themselves, and a
    /// peer that stopped reading must not hold the session). Idempotent.
    void close();

  private:
    boost::asio::ip::tcp::socket m_socket;
    std::shared_ptr<boost::asio::ssl::context> m_context;
    std::optional<boost::asio::ssl::stream<boost::asio::ip::tcp::socket&>> m_tls;
};

}  // namespace fovea::server
