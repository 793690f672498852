// fovea-server's options resolved without a process: the defaults, every duration and size
// as the help states it, and the refusals the command line must turn into exit 2.

#include <gtest/gtest.h>

#include <fstream>

#include "common/util/errors.hpp"
#include "server/server_options.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::test {
namespace {

using namespace std::chrono_literals;
using server::ServerConfig;
using server::ServerOptions;

// Parses `args` as fovea-server's command line into fresh options.
ServerOptions parsed(std::vector<std::string> args) {
    CLI::App app;
    ServerOptions o;
    server::add_server_options(app, o);
    std::reverse(args.begin(), args.end());  // CLI11 takes a vector in reverse order
    app.parse(args);
    return o;
}

TEST(ServerOptions, TheDefaultsAreTheOnesTheHelpStates) {
    const ServerOptions o = parsed({});
    const ServerConfig c = server::resolve_server_options(o);
    EXPECT_EQ(c.bind, "127.0.0.1");
    EXPECT_EQ(c.port, 7700);
    EXPECT_EQ(c.threads, 2);
    EXPECT_EQ(c.max_clients, 64);
    EXPECT_EQ(c.max_per_address, 16);
    EXPECT_TRUE(c.modelled);
    EXPECT_EQ(c.bandwidth_bps, 0u);
    EXPECT_EQ(c.limits.idle_timeout, 120s);
    EXPECT_EQ(c.limits.stall_timeout, 30s);
    EXPECT_EQ(c.limits.hello_timeout, 10s);
    EXPECT_EQ(c.limits.frame_timeout, 10s);
    EXPECT_EQ(c.limits.min_bandwidth_bps, 64000u);
    EXPECT_EQ(c.limits.control_soft_bytes, 262144u);
    EXPECT_EQ(c.limits.control_hard_bytes, 262144u + (4u << 20));
    EXPECT_EQ(server::cache_dir_of(o), "") << "the phantoms have no cache";
}

TEST(ServerOptions, DurationsSizesAndTheCacheFolderResolve) {
    const ServerOptions o = parsed({"--data", "/d", "--idle-timeout", "2min", "--stall-timeout",
                                    "250ms", "--hello-timeout", "3", "--frame-timeout", "1.5",
                                    "--bandwidth", "10MB/s", "--control-queue", "4194304",
                                    "--encoding", "zstd", "--port", "0"});
    const ServerConfig c = server::resolve_server_options(o);
    EXPECT_EQ(c.limits.idle_timeout, 120s);
    EXPECT_EQ(c.limits.stall_timeout, 250ms);
    EXPECT_EQ(c.limits.hello_timeout, 3s) << "a bare number is seconds";
    EXPECT_EQ(c.limits.frame_timeout, 1500ms);
    EXPECT_EQ(c.bandwidth_bps, 80'000'000u);
    EXPECT_EQ(c.limits.control_soft_bytes, 4194304u);
    EXPECT_EQ(c.limits.control_hard_bytes, 4u * 4194304) << "four times the soft cap, when larger";
    EXPECT_FALSE(c.modelled);
    EXPECT_EQ(c.port, 0);
    EXPECT_EQ(server::cache_dir_of(o), "/d/.fovea-cache");
    EXPECT_EQ(server::cache_dir_of(parsed({"--data", "/d", "--cache", "/c"})), "/c");
}

TEST(ServerOptions, RefusalsNameTheOption) {
    const auto refusal = [](std::vector<std::string> args) {
        try {
            server::resolve_server_options(parsed(std::move(args)));
        } catch (const common::UsageError& e) {
            return std::string(e.what());
        }
        return std::string("accepted");
    };
    EXPECT_NE(refusal({"--idle-timeout", "10ms"}).find("--idle-timeout"), std::string::npos);
    EXPECT_NE(refusal({"--stall-timeout", "25h"}).find("--stall-timeout"), std::string::npos);
    EXPECT_NE(refusal({"--hello-timeout", "soon"}).find("--hello-timeout"), std::string::npos);
    EXPECT_NE(refusal({"--bandwidth", "fast"}).find("fast"), std::string::npos);
    TempDir tmp;
    std::ofstream(tmp / "token") << "s3cret\n";
    EXPECT_NE(refusal({"--token-file", (tmp / "token").string()})
                  .find("--token-file without --tls-cert/--tls-key"),
              std::string::npos);
    const ServerConfig plain = server::resolve_server_options(
        parsed({"--token-file", (tmp / "token").string(), "--allow-plaintext-token"}));
    EXPECT_EQ(plain.token, "s3cret");
    EXPECT_THROW(parsed({"--encoding", "gzip"}), CLI::ValidationError);
    EXPECT_THROW(parsed({"--control-queue", "100"}), CLI::ValidationError);
}

}  // namespace
}  // namespace fovea::test
