#include "server/server.hpp"

#include <boost/asio.hpp>
#include <cmath>
#include <fstream>
#include <thread>

#include "common/util/errors.hpp"
#include "server/session.hpp"

namespace fovea::server {

namespace asio = boost::asio;
using asio::ip::tcp;

class ServerImpl {
  public:
    explicit ServerImpl(std::shared_ptr<ServerContext> context)
        : m_context(std::move(context)),
          m_control(asio::make_strand(m_io)),
          m_acceptor(m_control),
          m_signals(m_control),
          m_accept_timer(m_control),
          m_registry(std::make_shared<SessionRegistry>()) {
        const auto& config = m_context->config;
        if (config.tls_cert_file.empty() != config.tls_key_file.empty()) {
            throw common::UsageError("--tls-cert and --tls-key go together: give both or neither");
        }
        if (!config.tls_cert_file.empty()) {
            m_tls = make_server_tls_context(config.tls_cert_file, config.tls_key_file);
        }
    }

    void listen() {
        const auto& config = m_context->config;
        boost::system::error_code ec;
        const auto address = asio::ip::make_address(config.bind, ec);
        if (ec) throw common::UsageError("--bind '" + config.bind + "' is not an IP address");
        const tcp::endpoint endpoint(address, config.port);
        m_acceptor.open(endpoint.protocol(), ec);
        if (!ec) m_acceptor.set_option(tcp::acceptor::reuse_address(true), ec);
        if (!ec) m_acceptor.bind(endpoint, ec);
        if (!ec) m_acceptor.listen(asio::socket_base::max_listen_connections, ec);
        if (ec) {
            throw std::runtime_error("cannot listen on " + config.bind + ":" +
                                     std::to_string(config.port) + ": " + ec.message());
        }
        m_port = m_acceptor.local_endpoint().port();
        if (!config.port_file.empty()) {
            // Written whole under a temporary name, so a reader never sees a partial number.
            const auto tmp = config.port_file.string() + ".tmp";
            std::ofstream(tmp) << m_port << "\n";
            std::filesystem::rename(tmp, config.port_file);
        }
        m_context->log("listening on " + config.bind + ":" + std::to_string(m_port) +
                       (m_tls ? " (TLS)" : " (plain TCP)"));
        accept();
    }

    void accept() {
        m_acceptor.async_accept(
            asio::make_strand(m_io), [this](boost::system::error_code ec, tcp::socket socket) {
                if (ec) {
                    if (!m_acceptor.is_open() || ec == asio::error::operation_aborted) return;
                    // Out of descriptors (EMFILE) or memory, accept fails at once again: wait,
                    // rather than spin a core and flood the log.
                    const auto wait = m_backoff.on_error();
                    m_context->log(std::string("accept failed: ") + ec.message() +
                                   "; retrying in " + std::to_string(wait.count()) + " ms");
                    m_accept_timer.expires_after(wait);
                    m_accept_timer.async_wait([this](boost::system::error_code timer_ec) {
                        if (!timer_ec && m_acceptor.is_open()) accept();
                    });
                    return;
                }
                m_backoff.on_success();
                boost::system::error_code nodelay_ec;
                socket.set_option(tcp::no_delay(true), nodelay_ec);
                start_session(std::move(socket), m_context, m_registry, m_tls);
                accept();
            });
    }

    void run(bool handle_signals) {
        if (handle_signals) {
            m_signals.add(SIGINT);
            m_signals.add(SIGTERM);
            m_signals.async_wait([this](boost::system::error_code ec, int signal) {
                if (ec) return;
                m_context->log("signal " + std::to_string(signal) + ": shutting down");
                stop();
            });
        }
        const int threads = std::max(1, m_context->config.threads);
        std::vector<std::thread> pool;
        for (int i = 1; i < threads; ++i) pool.emplace_back([this] { m_io.run(); });
        m_io.run();
        for (auto& t : pool) t.join();
    }

    void stop() {
        asio::post(m_control, [this] {
            if (m_stopping) return;
            m_stopping = true;
            boost::system::error_code ec;
            m_acceptor.close(ec);
            m_accept_timer.cancel();
            m_signals.cancel(ec);
            m_registry->shut_down_all();
            // Sessions flush their Error and close; run() returns once they are gone. A peer
            // that never reads cannot hold the process: after a grace period it stops anyway.
            wait_for_sessions(std::chrono::steady_clock::now() + std::chrono::seconds(2));
        });
    }

    std::uint16_t port() const { return m_port; }

  private:
    void wait_for_sessions(std::chrono::steady_clock::time_point deadline) {
        if (m_registry->size() == 0 || std::chrono::steady_clock::now() > deadline) {
            m_io.stop();
            return;
        }
        auto poll = std::make_shared<asio::steady_timer>(m_io, std::chrono::milliseconds(20));
        poll->async_wait(
            [this, poll, deadline](boost::system::error_code) { wait_for_sessions(deadline); });
    }

    std::shared_ptr<ServerContext> m_context;
    std::shared_ptr<asio::ssl::context> m_tls;  // null: plain TCP
    asio::io_context m_io;
    // The acceptor, the signals and the accept timer are touched from their handlers and from
    // stop(); one strand serialises them across the I/O threads (a race TSan found).
    asio::strand<asio::io_context::executor_type> m_control;
    tcp::acceptor m_acceptor;
    asio::signal_set m_signals;
    asio::steady_timer m_accept_timer;
    AcceptBackoff m_backoff;
    std::shared_ptr<SessionRegistry> m_registry;
    std::uint16_t m_port = 0;
    bool m_stopping = false;
};

Server::Server(std::shared_ptr<ServerContext> context)
    : m_impl(std::make_unique<ServerImpl>(std::move(context))) {}
Server::~Server() = default;
void Server::listen() { m_impl->listen(); }
std::uint16_t Server::port() const { return m_impl->port(); }
void Server::run(bool handle_signals) { m_impl->run(handle_signals); }
void Server::stop() { m_impl->stop(); }

}  // namespace fovea::server
