#pragma once
// fovea-server's command line: the options (add_server_options), and what they mean once
// checked together (resolve_server_options), apart from main so that a test can reach them
// without a process.

#include <CLI/CLI.hpp>
#include <string>

#include "server/server.hpp"

namespace fovea::server {

/// The options as given on the command line; resolve_server_options turns them into a
/// ServerConfig.
struct ServerOptions {
    std::string data_dir;   ///< empty: the built-in phantoms
    std::string cache_dir;  ///< empty: DATA/.fovea-cache (none for the phantoms)
    int levels = -1;        ///< wavelet levels; -1: per data set
    std::string bandwidth, token_file, encoding = "modelled";
    bool allow_plaintext_token = false;
    // Durations as every program takes them: 250ms, 30s, 2min; a bare number is seconds.
    std::string idle = "120s", stall = "30s", hello = "10s", frame = "10s";
    std::string min_bandwidth = "64k";
    std::size_t control_bytes = SessionLimits{}.control_soft_bytes;
    ServerConfig config;  ///< the options that need no resolving (bind, port, threads, ...)
};

/// Adds every option of fovea-server to `app`, bound to `options`.
void add_server_options(CLI::App& app, ServerOptions& options);

/// The ServerConfig the options mean. Throws common::UsageError
/// naming the option (a duration outside 50ms..24h, a bad bandwidth, a token without TLS) or
/// common::FormatError naming the token file.
ServerConfig resolve_server_options(const ServerOptions& options);

/// The cache folder the options name: --cache, else DATA/.fovea-cache, else none (phantoms).
std::string cache_dir_of(const ServerOptions& options);

}  // namespace fovea::server
