#pragma once
// A real fovea-server child process for integration tests: started on a free loopback port
// (--port 0 --port-file), its log captured to a file, stopped with SIGTERM on destruction.

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "tests/support/test_support.hpp"

namespace fovea::test {

class ServerProcess {
  public:
    /// Starts `binary` with `args` plus --port 0 --port-file …, and waits (up to `timeout`)
    /// until it listens. The calling test fails when it does not.
    ServerProcess(const std::string& binary, std::vector<std::string> args,
                  std::chrono::milliseconds timeout = std::chrono::seconds(60));
    ~ServerProcess();
    ServerProcess(const ServerProcess&) = delete;
    ServerProcess& operator=(const ServerProcess&) = delete;

    std::uint16_t port() const { return m_port; }
    /// The server's process id (−1 once stopped).
    pid_t pid() const { return m_pid; }
    bool running();
    /// Sends SIGTERM and waits for the exit; returns the exit code (−1 when killed by a signal).
    int stop(std::chrono::milliseconds timeout = std::chrono::seconds(10));
    /// Everything the server logged so far.
    std::string log() const;

  private:
    TempDir m_dir;
    pid_t m_pid = -1;
    std::uint16_t m_port = 0;
    int m_exit_code = -1;
};

}  // namespace fovea::test
