#include "server/session_stream.hpp"

#include "common/util/errors.hpp"

namespace fovea::server {

namespace asio = boost::asio;
namespace ssl = asio::ssl;
using asio::ip::tcp;

std::shared_ptr<ssl::context> make_server_tls_context(const std::string& cert_file,
                                                      const std::string& key_file) {
    auto context = std::make_shared<ssl::context>(ssl::context::tls_server);
    ::SSL_CTX_set_min_proto_version(context->native_handle(), TLS1_2_VERSION);
    context->set_options(ssl::context::default_workarounds | ssl::context::single_dh_use);
    boost::system::error_code ec;
    context->use_certificate_chain_file(cert_file, ec);
    if (ec) {
        throw common::UsageError("--tls-cert " + cert_file +
                                 ": not a readable PEM certificate chain: " + ec.message());
    }
    // OpenSSL checks the key against the certificate loaded above as it loads it.
    context->use_private_key_file(key_file, ssl::context::pem, ec);
    if (ec) {
        throw common::UsageError(
            "--tls-key " + key_file +
            ": not a readable PEM private key of --tls-cert's certificate: " + ec.message());
    }
    return context;
}

SessionStream::SessionStream(tcp::socket socket, std::shared_ptr<ssl::context> tls)
    : m_socket(std::move(socket)), m_context(std::move(tls)) {
    if (m_context) m_tls.emplace(m_socket, *m_context);
}

asio::awaitable<void> SessionStream::handshake() {
    if (m_tls) co_await m_tls->async_handshake(ssl::stream_base::server, asio::use_awaitable);
}

asio::awaitable<std::size_t> SessionStream::read_some(asio::mutable_buffer buffer) {
    if (m_tls) co_return co_await m_tls->async_read_some(buffer, asio::use_awaitable);
    co_return co_await m_socket.async_read_some(buffer, asio::use_awaitable);
}

asio::awaitable<void> SessionStream::write(asio::const_buffer buffer) {
    if (m_tls) {
        co_await asio::async_write(*m_tls, buffer, asio::use_awaitable);
    } else {
        co_await asio::async_write(m_socket, buffer, asio::use_awaitable);
    }
}

void SessionStream::close() {
    boost::system::error_code ec;
    m_socket.shutdown(tcp::socket::shutdown_both, ec);
    m_socket.close(ec);
}

}  // namespace fovea::server
