#include "client/net/connection.hpp"

#include <boost/asio.hpp>

#include "common/util/errors.hpp"

namespace fovea::client {

namespace asio = boost::asio;
using asio::ip::tcp;

namespace {

// Blocking calls with timeouts: each operation is started asynchronously and the private
// io_context is run for at most the timeout (the pattern of Asio's blocking_tcp_client).
class AsioConnection final : public Connection {
  public:
    AsioConnection() : m_socket(m_io) {}

    void open(const std::string& host, std::uint16_t port, std::chrono::milliseconds timeout) {
        m_where = host + ":" + std::to_string(port);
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
    }

    void send(const proto::Message& message, std::chrono::milliseconds timeout) override {
        std::vector<std::uint8_t> frame;
        proto::append_message(frame, message);
        boost::system::error_code result = asio::error::would_block;
        asio::async_write(m_socket, asio::buffer(frame),
                          [&](const boost::system::error_code& e, std::size_t) { result = e; });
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
                throw NetError(std::string("bad frame from ") + m_where + ": " +
                               proto::to_string(status));
            }
            const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                deadline - std::chrono::steady_clock::now());
            if (left.count() <= 0) {
                throw NetError("timed out waiting for " + m_where, std::nullopt, true);
            }
            boost::system::error_code result = asio::error::would_block;
            std::size_t n = 0;
            m_socket.async_read_some(asio::buffer(m_buffer),
                                     [&](const boost::system::error_code& e, std::size_t got) {
                                         result = e;
                                         n = got;
                                     });
            run_for(left, result);
            if (result == asio::error::timed_out) {
                throw NetError("timed out waiting for " + m_where, std::nullopt, true);
            }
            if (result) {
                throw NetError("the connection to " + m_where + " was closed: " + result.message());
            }
            m_received += n;
            m_decoder.feed({m_buffer.data(), n});
        }
        proto::Message message;
        std::string why;
        if (proto::decode_message(frame, message, &why) != proto::DecodeStatus::ok) {
            throw NetError(std::string("malformed ") + proto::message_type_name(frame.type) +
                           " from " + m_where + ": " + why);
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
    std::string m_where;
    proto::FrameDecoder m_decoder;
    std::array<std::uint8_t, 1 << 16> m_buffer{};
    std::uint64_t m_received = 0;
};

}  // namespace

std::unique_ptr<Connection> Connection::connect(const std::string& host, std::uint16_t port,
                                                std::chrono::milliseconds timeout) {
    auto c = std::make_unique<AsioConnection>();
    c->open(host, port, timeout);
    return c;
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
