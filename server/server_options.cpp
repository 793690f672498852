#include "server/server_options.hpp"

#include <algorithm>
#include <chrono>

#include "common/util/command_line.hpp"
#include "common/util/errors.hpp"
#include "common/util/token_file.hpp"

namespace fovea::server {

void add_server_options(CLI::App& app, ServerOptions& o) {
    app.add_option("--data", o.data_dir, "data set folder (default: the built-in phantoms)");
    app.add_option("--bind", o.config.bind, "listen address (default 127.0.0.1)");
    app.add_option("--port", o.config.port, "TCP port (default 7700; 0 = any free port)");
    app.add_option("--port-file", o.config.port_file, "write the bound port to this file");
    app.add_option("--cache", o.cache_dir, "preprocessing cache folder (default DATA/.fovea-cache)");
    app.add_option("--threads", o.config.threads, "I/O threads (default 2)")
        ->check(CLI::Range(1, 256));
    app.add_option("--levels", o.levels, "wavelet levels L (default: per data set)")
        ->check(CLI::Range(0, 14));
    app.add_option("--bandwidth", o.bandwidth, "per-session cap, e.g. 100M (bit/s) or 10MB/s");
    app.add_option("--max-clients", o.config.max_clients, "most concurrent sessions (default 64)")
        ->check(CLI::Range(1, 100000));
    app.add_option("--token-file", o.token_file,
                   "clients must present this file's token (its first line, without CR/LF) in "
                   "Hello; needs TLS or --allow-plaintext-token");
    app.add_option("--tls-cert", o.config.tls_cert_file,
                   "PEM certificate chain: serve over TLS (with --tls-key)");
    app.add_option("--tls-key", o.config.tls_key_file, "PEM private key of --tls-cert");
    app.add_flag("--allow-plaintext-token", o.allow_plaintext_token,
                 "accept --token-file without TLS, the token travelling in plain text");
    app.add_option("--name", o.config.name, "server name sent in Welcome");
    app.add_option("--encoding", o.encoding,
                   "NodeBatch encoding for clients of version 2 or later: modelled (fewer "
                   "bytes, default) or zstd (less server CPU a node)")
        ->check(CLI::IsMember({"modelled", "zstd"}));
    app.add_option("--max-per-address", o.config.max_per_address,
                   "most concurrent sessions from one client address (default 16; 0 = no cap)")
        ->check(CLI::Range(0, 100000));
    app.add_option("--idle-timeout", o.idle,
                   "how long a client may send no whole frame while nothing is sent (default "
                   "120s; 50ms..24h)");
    app.add_option("--stall-timeout", o.stall,
                   "how long a session with something to send may write nothing, pacing waits "
                   "included (default 30s)");
    app.add_option("--hello-timeout", o.hello, "from connect to Hello (default 10s)");
    app.add_option("--frame-timeout", o.frame,
                   "how long a client frame may take from its first byte to its last (default "
                   "10s)");
    app.add_option("--min-bandwidth", o.min_bandwidth,
                   "smallest pace a client may ask in Open/SetLimits (default 64k bit/s)");
    app.add_option("--control-queue", o.control_bytes,
                   "unsent answer bytes above which a session stops reading (default 262144)")
        ->check(CLI::Range(std::size_t{4096}, std::size_t{1} << 30));
}

ServerConfig resolve_server_options(const ServerOptions& o) {
    using namespace std::chrono_literals;
    const auto duration = [](const std::string& text, const char* option) {
        return common::cli::parse_duration_in(text, option, 50ms, 24h);
    };
    ServerConfig config = o.config;
    config.modelled = o.encoding == "modelled";
    config.limits.idle_timeout = duration(o.idle, "--idle-timeout");
    config.limits.stall_timeout = duration(o.stall, "--stall-timeout");
    config.limits.hello_timeout = duration(o.hello, "--hello-timeout");
    config.limits.frame_timeout = duration(o.frame, "--frame-timeout");
    config.limits.min_bandwidth_bps = parse_bandwidth_bps(o.min_bandwidth);
    config.limits.control_soft_bytes = o.control_bytes;
    // The hard cap only has to hold one answer on top of the soft cap (the largest, a full
    // DatasetList, is about 1.3 MB).
    config.limits.control_hard_bytes =
        std::max<std::size_t>(4 * o.control_bytes, o.control_bytes + (4 << 20));
    if (!o.bandwidth.empty()) config.bandwidth_bps = parse_bandwidth_bps(o.bandwidth);
    if (!o.token_file.empty()) config.token = common::read_token_file(o.token_file);
    const bool tls = !config.tls_cert_file.empty() || !config.tls_key_file.empty();
    if (!config.token.empty() && !tls && !o.allow_plaintext_token) {
        throw common::UsageError(
            "--token-file without --tls-cert/--tls-key: clients would send the token in "
            "plain text; serve over TLS, or add --allow-plaintext-token to accept that");
    }
    return config;
}

std::string cache_dir_of(const ServerOptions& o) {
    if (!o.cache_dir.empty() || o.data_dir.empty()) return o.cache_dir;
    return o.data_dir + "/.fovea-cache";
}

}  // namespace fovea::server
