#include "client/net/connection.hpp"

#include <boost/asio.hpp>
#include <boost/asio/ssl.hpp>
#include <optional>

#include "common/util/errors.hpp"
#include "common/util/token_file.hpp"

namespace fovea::client {

namespace asio = boost::asio;
namespace ssl = asio::ssl;
using asio::ip::tcp;

namespace {

// Blocking calls with timeouts: each operation is started asynchronously and the private
// io_context is run for at most the timeout (the pattern of Asio's blocking_tcp_client). With
// TLS the same calls go through an ssl::stream over the socket; nothing else differs.
class AsioConnection final : public Connection {
  public:
    AsioConnection() : m_socket(m_io) {}

    void open(const std::string& host, std::uint16_t port, std::chrono::milliseconds timeout,
              const TlsOptions& tls) {
        const auto deadline = std::chrono::steady_clock::now() + timeout;
        m_where = host + ":" + std::to_string(port);
        // The CA file is the user's mistake, not the network's: refuse it before connecting.
        if (tls.enabled) m_tls_context.emplace(client_context(tls));
        tcp::resolver resolver(m_io);
        boost::system::error_code ec;
        const auto endpoints = resolver.resolve(host, std::to_string(port), ec);
        if (ec) throw NetError("cannot resolve " + m_where + ": " + ec.message());
        boost::system::error_code result = asio::error::would_block;
        asio::async_connect(
            m_socket, endpoints,
            [&](const boost::system::error_code& e, const tcp::endpoint&) { result = e; });
        run_for(timeout, result);
        if (result)
            throw NetError("cannot connect to fovea-server at " + m_where + ": " +
                           result.message());
        m_socket.set_option(tcp::no_delay(true), ec);
        if (m_tls_context) handshake(host, deadline);
    }
    void send(const proto::Message& message, std::chrono::milliseconds timeout) override {
        std::vector<std::uint8_t> frame;
        proto::append_message(frame, message, m_version);
        boost::system::error_code result = asio::error::would_block;
        auto done = [&](const boost::system::error_code& e, std::size_t) { result = e; };
        if (m_tls) {
            asio::async_write(*m_tls, asio::buffer(frame), done);
        } else {
            asio::async_write(m_socket, asio::buffer(frame), done);
        }
        run_for(timeout, result);
        if (result) throw NetError("lost the connection to " + m_where + ": " + result.message());
    }

    proto::Message receive(std::chrono::milliseconds timeout,
                           std::vector<std::uint8_t>* raw_frame) override {
        const auto deadline = std::chrono::steady_clock::now() + timeout;
        proto::Frame frame;
        while (true) {
            const proto::DecodeStatus status = m_decoder.next(frame);
            if (status == proto::DecodeStatus::ok) break;
            if (status != proto::DecodeStatus::need_more) {
                // A TLS record starts 0x15 (alert) or 0x16 (handshake): a TLS server.
                const bool tls_answer = !m_tls && (m_first_byte == 0x15 || m_first_byte == 0x16);
                throw NetError(std::string("bad frame from ") + m_where + ": " +
                               proto::to_string(status) +
                               (tls_answer ? " (the server speaks TLS: give --tls)" : ""));
            }
            const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                deadline - std::chrono::steady_clock::now());
            if (left.count() <= 0) {
                throw NetError("timed out waiting for " + m_where, std::nullopt, true);
            }
            boost::system::error_code result = asio::error::would_block;
            std::size_t n = 0;
            auto done = [&](const boost::system::error_code& e, std::size_t got) {
                result = e;
                n = got;
            };
            if (m_tls) {
                m_tls->async_read_some(asio::buffer(m_buffer), done);
            } else {
                m_socket.async_read_some(asio::buffer(m_buffer), done);
            }
            run_for(left, result);
            if (result == asio::error::timed_out) {
                throw NetError("timed out waiting for " + m_where, std::nullopt, true);
            }
            if (result) {
                // A TLS server drops a plain client at its first bytes, before any answer.
                const std::string hint = m_received == 0 && !m_tls
                                             ? " before any answer (a TLS server, one started with "
                                               "--tls-cert, needs --tls)"
                                             : "";
                throw NetError("the connection to " + m_where + " was closed" + hint + ": " +
                               result.message());
            }
            if (m_received == 0 && n > 0) m_first_byte = m_buffer[0];
            m_received += n;
            m_decoder.feed({m_buffer.data(), n});
        }
        proto::Message message;
        std::string why;
        if (proto::decode_message(frame, message, &why, m_version) != proto::DecodeStatus::ok) {
            throw NetError(std::string("malformed ") + proto::message_type_name(frame.type) +
                           " from " + m_where + ": " + why);
        }
        // The session's version picks the layout of what follows (PROTOCOL.md §7.2).
        if (const auto* welcome = std::get_if<proto::Welcome>(&message)) {
            if (!proto::speaks_version(welcome->version)) {
                throw NetError(m_where + ": " + proto::welcome_refusal(welcome->version));
            }
            m_version = welcome->version;
        }
        if (raw_frame) {
            raw_frame->clear();
            proto::append_frame(*raw_frame, frame.type, frame.payload);
        }
        return message;
    }

    std::uint64_t bytes_received() const override { return m_received; }

    void close() override {
        boost::system::error_code ec;
        m_socket.shutdown(tcp::socket::shutdown_both, ec);
        m_socket.close(ec);
    }

  private:
    static ssl::context client_context(const TlsOptions& tls) {
        ssl::context context(ssl::context::tls_client);
        ::SSL_CTX_set_min_proto_version(context.native_handle(), TLS1_2_VERSION);
        context.set_verify_mode(ssl::verify_peer);
        boost::system::error_code ec;
        if (tls.ca_file.empty()) {
            context.set_default_verify_paths(ec);
            if (ec) throw NetError("cannot load the system's trusted CAs: " + ec.message());
        } else {
            context.load_verify_file(tls.ca_file, ec);
            if (ec) {
                throw common::UsageError("--ca " + tls.ca_file +
                                         ": not a readable PEM certificate: " + ec.message());
            }
        }
        return context;
    }

    void handshake(const std::string& host, std::chrono::steady_clock::time_point deadline) {
        m_tls.emplace(m_socket, *m_tls_context);
        boost::system::error_code ec;
        const bool is_address = (asio::ip::make_address(host, ec), !ec);
        // SNI, for a server behind a name-based proxy; an address is never sent as a name.
        if (!is_address) ::SSL_set_tlsext_host_name(m_tls->native_handle(), host.c_str());
        std::string verify_failure;
        m_tls->set_verify_callback(
            [&verify_failure, host, check = ssl::host_name_verification(host)](
                bool preverified, ssl::verify_context& vc) {
                if (!preverified) {
                    if (verify_failure.empty()) {
                        verify_failure = ::X509_verify_cert_error_string(
                            ::X509_STORE_CTX_get_error(vc.native_handle()));
                    }
                    return false;
                }
                if (!check(preverified, vc)) {
                    verify_failure = "the certificate does not name " + host;
                    return false;
                }
                return true;
            });
        boost::system::error_code result = asio::error::would_block;
        m_tls->async_handshake(ssl::stream_base::client,
                               [&](const boost::system::error_code& e) { result = e; });
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now());
        run_for(std::max(left, std::chrono::milliseconds(1)), result);
        if (!result) return;
        if (!verify_failure.empty()) {
            throw NetError("TLS handshake with fovea-server at " + m_where +
                           " failed: certificate verification failed: " + verify_failure);
        }
        throw NetError("TLS handshake with fovea-server at " + m_where +
                       " failed: " + result.message() +
                       " (a server started without --tls-cert speaks plain TCP)");
    }

    void run_for(std::chrono::milliseconds timeout, boost::system::error_code& result) {
        m_io.restart();
        m_io.run_for(timeout);
        if (!m_io.stopped()) {
            // The operation did not finish in time: cancel it and let it complete.
            boost::system::error_code ec;
            m_socket.cancel(ec);
            m_io.restart();
            m_io.run();
            if (result == asio::error::operation_aborted || result == asio::error::would_block) {
                result = asio::error::timed_out;
            }
        }
    }

    asio::io_context m_io;
    tcp::socket m_socket;
    std::optional<ssl::context> m_tls_context;
    std::optional<ssl::stream<tcp::socket&>> m_tls;  // over m_socket, which stays the owner
    std::string m_where;
    proto::FrameDecoder m_decoder;
    // Hello and Welcome read alike in every version; what comes later, in the Welcome's.
    std::uint16_t m_version = proto::protocol_version;
    std::array<std::uint8_t, 1 << 16> m_buffer{};
    std::uint64_t m_received = 0;
    int m_first_byte = -1;
};

}  // namespace

std::unique_ptr<Connection> Connection::connect(const std::string& host, std::uint16_t port,
                                                std::chrono::milliseconds timeout,
                                                const TlsOptions& tls) {
    auto c = std::make_unique<AsioConnection>();
    c->open(host, port, timeout, tls);
    return c;
}

Access resolve_access(bool tls, const std::string& ca_file, const std::string& token_file,
                      bool allow_plaintext_token) {
    Access access;
    access.tls = {tls, ca_file};
    if (!ca_file.empty() && !tls) {
        throw common::UsageError("--ca " + ca_file + " needs --tls (it checks a TLS server)");
    }
    if (!token_file.empty()) {
        access.token = common::read_token_file(token_file);
        if (!tls && !allow_plaintext_token) {
            throw common::UsageError("--token-file " + token_file +
                                     " without --tls would send the token in plain text; add "
                                     "--tls, or --allow-plaintext-token to send it anyway");
        }
    }
    return access;
}

std::pair<std::string, std::uint16_t> parse_host_port(const std::string& text) {
    const auto colon = text.rfind(':');
    if (colon == std::string::npos || colon == 0 || colon + 1 == text.size()) {
        throw common::UsageError("--server '" + text + "': expected HOST:PORT");
    }
    const std::string port_text = text.substr(colon + 1);
    int port = 0;
    try {
        std::size_t used = 0;
        port = std::stoi(port_text, &used);
        if (used != port_text.size()) port = -1;
    } catch (const std::exception&) {
        port = -1;
    }
    if (port < 1 || port > 65535) {
        throw common::UsageError("--server '" + text + "': port must be 1..65535");
    }
    std::string host = text.substr(0, colon);
    if (host.size() > 2 && host.front() == '[' && host.back() == ']') {
        host = host.substr(1, host.size() - 2);
    }
    return {host, static_cast<std::uint16_t>(port)};
}

}  // namespace fovea::client
