// fovea-server: see server/README.md. Parses the command line (server_options), loads the data
// sets (load_datasets), then listens until SIGINT or SIGTERM.
#include <CLI/CLI.hpp>
#include <chrono>
#include <ctime>
#include <iostream>
#include <mutex>

#include "common/util/command_line.hpp"
#include "common/util/errors.hpp"
#include "server/load_datasets.hpp"
#include "server/server.hpp"
#include "server/server_options.hpp"

int main(int argc, char** argv) {
    using namespace fovea::server;
    CLI::App app{"fovea-server: streams wavelet coefficients of volumes in foveal order"};
    ServerOptions options;
    add_server_options(app, options);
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
        auto context = std::make_shared<ServerContext>();
        context->config = resolve_server_options(options);
        context->log = log;
        // Certificate and key are checked before the data sets load, which can take minutes.
        Server server(context);
        load_datasets(*context, options.data_dir, cache_dir_of(options), options.levels);
        const bool tls =
            !context->config.tls_cert_file.empty() || !context->config.tls_key_file.empty();
        log("serving " + std::to_string(context->volumes.size() + context->maps.size()) +
            " data sets" + (context->config.token.empty() ? "" : " (token required)") +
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
