#pragma once
// A client's connection to fovea-server, plain TCP or TLS: frames in, frames out, with
// timeouts. Asio and OpenSSL live only here (and in server/); callers see messages. The frames
// inside TLS are the same bytes as over plain TCP (PROTOCOL.md §1.5).

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "proto/wire.hpp"

namespace fovea::client {

/// A connection failure: unreachable server, timeout, dropped connection, a bad frame, or an
/// Error message from the server (then code() is its wire code).
class NetError : public std::runtime_error {
  public:
    NetError(const std::string& what, std::optional<proto::ErrorCode> code = std::nullopt,
             bool timed_out = false)
        : std::runtime_error(what), m_code(code), m_timed_out(timed_out) {}
    std::optional<proto::ErrorCode> code() const { return m_code; }
    /// True when nothing arrived within the timeout (the connection itself is still fine).
    bool timed_out() const { return m_timed_out; }

  private:
    std::optional<proto::ErrorCode> m_code;
    bool m_timed_out = false;
};

/// True when the server refused a value the user gave — a data set name, a fovea, another
/// argument — so the front ends exit 2 (usage), as for a bad option, not 1 (failure).
inline bool refused_as_usage(const NetError& e) {
    if (!e.code()) return false;
    switch (*e.code()) {
        case proto::ErrorCode::unknown_dataset:
        case proto::ErrorCode::invalid_name:
        case proto::ErrorCode::bad_fovea:
        case proto::ErrorCode::bad_argument:
            return true;
        default:
            return false;
    }
}

/// How a client reaches a server beyond its address.
struct TlsOptions {
    bool enabled = false;  ///< TLS (1.2 or later) instead of plain TCP
    /// PEM file of the CA that must have signed the server's certificate; empty = the
    /// system's trusted CAs. The certificate must also name the host given to connect().
    std::string ca_file;
};

/// What the security flags of a client's command line resolve to.
struct Access {
    TlsOptions tls;
    std::string token;  ///< sent in Hello; empty when the server needs none
};

/// Resolves --tls, --ca, --token-file and --allow-plaintext-token (PROTOCOL.md §1.5): reads
/// the token (common::read_token_file), and refuses --ca without --tls and a token over plain
/// TCP unless `allow_plaintext_token`. Throws common::UsageError naming the flag or file.
Access resolve_access(bool tls, const std::string& ca_file, const std::string& token_file,
                      bool allow_plaintext_token);

class Connection {
  public:
    /// Connects to host:port within `timeout` (the TLS handshake included, with `tls`);
    /// throws NetError naming the address and why: unreachable, a failed handshake, a
    /// certificate that does not verify against the CA or does not name `host`.
    static std::unique_ptr<Connection> connect(const std::string& host, std::uint16_t port,
                                               std::chrono::milliseconds timeout,
                                               const TlsOptions& tls = {});
    virtual ~Connection() = default;

    /// Sends one message (blocking, within `timeout`).
    virtual void send(const proto::Message& message,
                      std::chrono::milliseconds timeout = std::chrono::seconds(10)) = 0;
    /// The next message from the server, waiting at most `timeout`. `raw_frame`, when given,
    /// receives the frame's bytes exactly as they arrived (for recordings). Throws NetError on
    /// timeout, disconnect or a bad frame. An Error message is returned, not thrown.
    virtual proto::Message receive(std::chrono::milliseconds timeout,
                                   std::vector<std::uint8_t>* raw_frame = nullptr) = 0;
    /// Bytes received so far, frame headers included.
    virtual std::uint64_t bytes_received() const = 0;
    virtual void close() = 0;
};

/// The next message, required to be a T: an Error from the server is thrown as NetError with
/// its code and sentence, any other message as NetError naming it.
template <class T>
T expect_message(Connection& c, std::chrono::milliseconds timeout = std::chrono::seconds(30)) {
    proto::Message m = c.receive(timeout);
    if (const auto* e = std::get_if<proto::Error>(&m)) throw NetError(e->sentence, e->code);
    if (!std::holds_alternative<T>(m)) {
        throw NetError(std::string("unexpected ") +
                       proto::message_type_name(proto::message_type(m)) + " from the server");
    }
    return std::get<T>(std::move(m));
}

/// Sends Hello (this protocol version, `client_name`, `token`) and returns the Welcome.
inline proto::Welcome say_hello(Connection& c, const std::string& client_name,
                                const std::string& token = "") {
    c.send(proto::make_hello(client_name, token));
    return expect_message<proto::Welcome>(c, std::chrono::seconds(10));
}

/// Splits "HOST:PORT"; throws common::UsageError naming the text.
std::pair<std::string, std::uint16_t> parse_host_port(const std::string& text);

}  // namespace fovea::client
