#pragma once
// The security flags every client command line shares (issue 10; PROTOCOL.md §1.5):
// --tls, --ca FILE, --token-file FILE, --allow-plaintext-token.

#include <CLI/CLI.hpp>
#include <string>

#include "client/net/connection.hpp"

namespace fovea::client {

/// The flags as given; resolve() checks them together and reads the token.
struct AccessArgs {
    bool tls = false;
    std::string ca_file;
    std::string token_file;
    bool allow_plaintext_token = false;

    /// Throws common::UsageError naming the flag or file (see resolve_access).
    Access resolve() const {
        return resolve_access(tls, ca_file, token_file, allow_plaintext_token);
    }
};

/// Adds the four flags to `app`, bound to `args`.
inline void add_access_options(CLI::App& app, AccessArgs& args) {
    app.add_flag("--tls", args.tls, "connect over TLS (the server runs with --tls-cert/--tls-key)");
    app.add_option("--ca", args.ca_file,
                   "PEM file of the CA the server's certificate must be signed by (with --tls; "
                   "default: the system's trusted CAs); the certificate must name the host of "
                   "--server");
    app.add_option("--token-file", args.token_file,
                   "send the token in FILE (its first line, without CR/LF) in Hello");
    app.add_flag("--allow-plaintext-token", args.allow_plaintext_token,
                 "send --token-file's token even without --tls, in plain text");
}

}  // namespace fovea::client
