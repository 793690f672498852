// fovea-server: see server/README.md.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <iostream>
#include <mutex>

#include "common/util/command_line.hpp"
#include "common/util/errors.hpp"
#include "common/util/token_file.hpp"
#include "server/server.hpp"

int main(int argc, char** argv) {
    using namespace fovea::server;
    CLI::App app{"fovea-server: streams wavelet coefficients of volumes in foveal order"};
    std::string data_dir, cache_dir, bandwidth, token_file;
    int levels = -1;
    ServerConfig config;
    app.add_option("--data", data_dir, "data set folder (default: the built-in phantoms)");
    app.add_option("--bind", config.bind, "listen address (default 127.0.0.1)");
    app.add_option("--port", config.port, "TCP port (default 7700; 0 = any free port)");
    app.add_option("--port-file", config.port_file, "write the bound port to this file");
    app.add_option("--cache", cache_dir, "preprocessing cache folder (default DATA/.fovea-cache)");
    app.add_option("--threads", config.threads, "I/O threads (default 2)")
        ->check(CLI::Range(1, 256));
    app.add_option("--levels", levels, "wavelet levels L (default: per data set)")
        ->check(CLI::Range(0, 14));
    app.add_option("--bandwidth", bandwidth, "per-session cap, e.g. 100M (bit/s) or 10MB/s");
    app.add_option("--max-clients", config.max_clients, "most concurrent sessions (default 64)")
        ->check(CLI::Range(1, 100000));
    app.add_option("--token-file", token_file,
                   "clients must present this file's token (its first line, without CR/LF) in "
                   "Hello; needs TLS or --allow-plaintext-token");
    app.add_option("--tls-cert", config.tls_cert_file,
                   "PEM certificate chain: serve over TLS (with --tls-key)");
    app.add_option("--tls-key", config.tls_key_file, "PEM private key of --tls-cert");
    bool allow_plaintext_token = false;
    app.add_flag("--allow-plaintext-token", allow_plaintext_token,
                 "accept --token-file without TLS, the token travelling in plain text");
    app.add_option("--name", config.name, "server name sent in Welcome");
    std::string encoding = "modelled";
    app.add_option("--encoding", encoding,
                   "NodeBatch encoding for clients of version 2 or later: modelled (fewer "
                   "bytes, default) or zstd (less server CPU a node)")
        ->check(CLI::IsMember({"modelled", "zstd"}));
    app.add_option("--max-per-address", config.max_per_address,
                   "most concurrent sessions from one client address (default 16; 0 = no cap)")
        ->check(CLI::Range(0, 100000));
    // Durations as every program takes them: 250ms, 30s, 2min; a bare number is seconds.
    std::string idle = "120s", stall = "30s", hello = "10s", frame = "10s";
    app.add_option("--idle-timeout", idle,
                   "how long a client may send no whole frame while nothing is sent (default "
                   "120s; 50ms..24h)");
    app.add_option("--stall-timeout", stall,
                   "how long a session with something to send may write nothing, pacing waits "
                   "included (default 30s)");
    app.add_option("--hello-timeout", hello, "from connect to Hello (default 10s)");
    app.add_option("--frame-timeout", frame,
                   "how long a client frame may take from its first byte to its last (default "
                   "10s)");
    std::string min_bandwidth = "64k";
    app.add_option("--min-bandwidth", min_bandwidth,
                   "smallest pace a client may ask in Open/SetLimits (default 64k bit/s)");
    std::size_t control_bytes = config.limits.control_soft_bytes;
    app.add_option("--control-queue", control_bytes,
                   "unsent answer bytes above which a session stops reading (default 262144)")
        ->check(CLI::Range(std::size_t{4096}, std::size_t{1} << 30));
    if (const auto code = fovea::common::cli::parse(app, "fovea-server", argc, argv, std::cout,
                                                    std::cerr)) {
        return *code;
    }

    std::mutex log_mutex;
    auto log = [&log_mutex](const std::string& line) {
        // Sessions log from every I/O thread: the local-time conversion (tzset's state) is
        // taken under the same lock as the write (a race TSan found with localtime).
        std::lock_guard lock(log_mutex);
        const auto now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
        std::tm local{};
        localtime_r(&now, &local);
        char stamp[32];
        std::strftime(stamp, sizeof stamp, "%F %T", &local);
        std::cerr << stamp << " fovea-server: " << line << std::endl;
    };
    try {
        using namespace std::chrono_literals;
        const auto duration = [](const std::string& text, const char* option) {
            return fovea::common::cli::parse_duration_in(text, option, 50ms, 24h);
        };
        config.modelled = encoding == "modelled";
        config.limits.idle_timeout = duration(idle, "--idle-timeout");
        config.limits.stall_timeout = duration(stall, "--stall-timeout");
        config.limits.hello_timeout = duration(hello, "--hello-timeout");
        config.limits.frame_timeout = duration(frame, "--frame-timeout");
        config.limits.min_bandwidth_bps = parse_bandwidth_bps(min_bandwidth);
        config.limits.control_soft_bytes = control_bytes;
        // The hard cap only has to hold one answer on top of the soft cap (the largest, a full
        // DatasetList, is about 1.3 MB).
        config.limits.control_hard_bytes =
            std::max<std::size_t>(4 * control_bytes, control_bytes + (4 << 20));
        if (!bandwidth.empty()) config.bandwidth_bps = parse_bandwidth_bps(bandwidth);
        if (!token_file.empty()) config.token = fovea::common::read_token_file(token_file);
        const bool tls = !config.tls_cert_file.empty() || !config.tls_key_file.empty();
        if (!config.token.empty() && !tls && !allow_plaintext_token) {
            throw fovea::common::UsageError(
                "--token-file without --tls-cert/--tls-key: clients would send the token in "
                "plain text; serve over TLS, or add --allow-plaintext-token to accept that");
        }
        auto context = std::make_shared<ServerContext>();
        context->config = config;
        context->log = log;
        // Certificate and key are checked before the data sets load, which can take minutes.
        Server server(context);
        context->catalog = data_dir.empty() ? Catalog::phantoms() : Catalog::scan(data_dir);
        for (const auto& w : context->catalog.warnings()) log(w);
        if (cache_dir.empty() && !data_dir.empty()) cache_dir = data_dir + "/.fovea-cache";
        TransformCache cache(cache_dir, log);
        for (const auto& entry : context->catalog.entries()) {
            try {
                if (entry.kind == fovea::proto::DatasetKind::map) {
                    auto map = ServedMap::load(entry.name, entry.source, cache_dir, log);
                    log("map " + entry.name + ": " +
                        std::to_string(map->topology().features.size()) + " features, " +
                        std::to_string(map->opened().total_tiles) + " tiles" +
                        (map->from_cache()
                             ? " (cached)"
                             : ", pyramid built in " +
                                   std::to_string(map->build_seconds()).substr(0, 5) + " s"));
                    context->maps[entry.name] = std::move(map);
                } else {
                    context->volumes[entry.name] = cache.load(entry, levels);
                }
            } catch (const std::exception& e) {
                // One unreadable file does not stop the others from being served.
                log("skipping " + entry.name + ": " + e.what());
            }
        }
        if (context->volumes.empty() && context->maps.empty()) {
            throw std::runtime_error("no data set could be loaded");
        }
        log("serving " + std::to_string(context->volumes.size() + context->maps.size()) +
            " data sets" + (config.token.empty() ? "" : " (token required)") +
            (tls ? " over TLS" : ""));
        server.listen();
        server.run(/*handle_signals=*/true);
        log("stopped after " + std::to_string(context->sessions_served.load()) + " sessions");
        return 0;
    } catch (const fovea::common::UsageError& e) {
        log(std::string("error: ") + e.what());
        return 2;
    } catch (const std::exception& e) {
        log(std::string("error: ") + e.what());
        return 1;
    }
}
