#pragma once
// fovea-server: serves a catalog's data sets to many clients over TCP (issue 3). Boost.Asio
// lives only in server/ session code and client/net/; this header shows none of it.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "common/util/bandwidth.hpp"
#include "server/catalog.hpp"
#include "server/served_map.hpp"
#include "server/served_volume.hpp"
#include "server/session_policy.hpp"

namespace fovea::server {

using common::parse_bandwidth_bps;

struct ServerConfig {
    std::string bind = "127.0.0.1";   ///< listen address; loopback unless told otherwise
    std::uint16_t port = 7700;        ///< 0: any free port (see port_file)
    std::filesystem::path port_file;  ///< when set, the bound port is written here
    int threads = 2;                  ///< I/O threads
    std::uint64_t bandwidth_bps = 0;  ///< per-session cap in bits/s; 0 = uncapped
    int max_clients = 64;
    std::string token;  ///< required in Hello when non-empty
    /// PEM certificate chain and private key: TLS for every session when both are set,
    /// plain TCP when both are empty (one without the other is a usage error).
    std::string tls_cert_file, tls_key_file;
    std::string name = "fovea-server";
    std::uint32_t batch_nodes = 4096;  ///< largest NodeBatch, nodes
    std::uint32_t batch_tiles = 32;    ///< largest TileBatch, tiles
    int zstd_level = 1;
    /// Send version-2 clients the modelled NodeBatch encoding (PROTOCOL.md §4.6): about a third
    /// fewer bytes than per-batch zstd, for more server CPU a node (docs/performance.md, "Bytes").
    bool modelled = true;
    int max_per_address = 16;  ///< most concurrent sessions from one client address; 0 = no cap
    SessionLimits limits;      ///< queues, minimum pace and timeouts of every session
};

/// Session totals, for the end-of-session log line and tests.
struct SessionFigures {
    std::uint64_t nodes = 0;
    std::uint64_t batches = 0;
    std::uint64_t coefficient_bytes = 0;  ///< uncompressed, 4 bytes a coefficient
    std::uint64_t wire_bytes = 0;         ///< everything written to the socket
    std::uint64_t fovea_moves = 0;        ///< SetFovea messages accepted
    std::uint64_t fovea_applied = 0;      ///< re-aims of the scheduler they caused (coalesced)
};

/// Everything sessions share: read-only after start, apart from the counters and the log.
struct ServerContext {
    ServerConfig config;
    Catalog catalog;
    std::map<std::string, std::shared_ptr<const ServedVolume>> volumes;
    std::map<std::string, std::shared_ptr<const ServedMap>> maps;
    std::function<void(const std::string&)> log;
    std::atomic<int> active_sessions{0};
    std::atomic<std::uint64_t> next_session_id{1};
    std::atomic<std::uint64_t> sessions_served{0};
    AddressCounter addresses;  ///< live sessions per client address (--max-per-address)
};

class ServerImpl;

/// The listening server. Thread safety: stop() may be called from any thread or a signal
/// handler's io context; everything else from the owning thread.
class Server {
  public:
    /// Loads the TLS certificate and key of context->config when it names them: throws
    /// common::UsageError naming the file when they cannot be used.
    explicit Server(std::shared_ptr<ServerContext> context);
    ~Server();
    /// Binds and listens; throws std::runtime_error naming the address when that fails.
    void listen();
    /// The bound port (after listen()).
    std::uint16_t port() const;
    /// Serves until stop() or SIGINT/SIGTERM (when handle_signals), on config.threads threads.
    void run(bool handle_signals);
    /// Stops accepting, ends every session with Error(shutting_down), and makes run() return.
    void stop();

  private:
    std::unique_ptr<ServerImpl> m_impl;
};

}  // namespace fovea::server
