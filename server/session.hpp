#pragma once
// One client session on Boost.Asio (issue 3; the structure of Asio's chat_server example):
// a reader coroutine that feeds a FrameDecoder and handles messages, a writer coroutine that
// is the only one to write (control frames first, then paced node batches), and a watchdog
// for idle and stalled peers. All three run on the session's strand, so the scheduler and the
// queues need no locks. Any error ends this session only.

// Boost 1.74's awaitable.hpp uses std::exchange without including <utility>; keep it first.
#include <utility>
// clang-format off: the order above matters
#include <boost/asio.hpp>
// clang-format on
#include <memory>
#include <mutex>
#include <vector>

#include "server/server.hpp"
#include "server/session_stream.hpp"

namespace fovea::server {

class SessionRegistry;

/// Starts a session on an accepted socket (whose executor is a strand): TLS with `tls`, plain
/// TCP when it is null.
void start_session(boost::asio::ip::tcp::socket socket, std::shared_ptr<ServerContext> context,
                   std::shared_ptr<SessionRegistry> registry,
                   std::shared_ptr<boost::asio::ssl::context> tls);

/// The live sessions, so a shutdown can reach them. Thread safety: all members lock.
class SessionRegistry {
  public:
    class Handle {
      public:
        virtual ~Handle() = default;
        /// Ends the session with Error(shutting_down); safe from any thread.
        virtual void shut_down() = 0;
    };
    void add(const std::shared_ptr<Handle>& s);
    void remove(const Handle* s);
    void shut_down_all();
    std::size_t size();

  private:
    std::mutex m_mutex;
    std::vector<std::weak_ptr<Handle>> m_sessions;
};

}  // namespace fovea::server
