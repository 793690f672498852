#include "tests/support/server_process.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <thread>

namespace fovea::test {

ServerProcess::ServerProcess(const std::string& binary, std::vector<std::string> args,
                             std::chrono::milliseconds timeout) {
    const auto port_file = m_dir / "port";
    const auto log_file = m_dir / "server.log";
    args.insert(args.begin(), binary);
    args.push_back("--port");
    args.push_back("0");
    args.push_back("--port-file");
    args.push_back(port_file.string());
    m_pid = ::fork();
    if (m_pid == 0) {
        const int fd = ::open(log_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        ::dup2(fd, 1);
        ::dup2(fd, 2);
        std::vector<char*> argv;
        for (auto& a : args) argv.push_back(a.data());
        argv.push_back(nullptr);
        ::execv(binary.c_str(), argv.data());
        ::_exit(127);
    }
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
        std::ifstream in(port_file);
        int port = 0;
        if (in >> port && port > 0) {
            m_port = static_cast<std::uint16_t>(port);
            return;
        }
        if (!running()) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ADD_FAILURE() << "fovea-server did not start listening; its log:\n" << log();
}

bool ServerProcess::running() {
    if (m_pid <= 0) return false;
    int status = 0;
    const pid_t r = ::waitpid(m_pid, &status, WNOHANG);
    if (r == m_pid) {
        m_exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        m_pid = -1;
        return false;
    }
    return true;
}

int ServerProcess::stop(std::chrono::milliseconds timeout) {
    if (!running()) return m_exit_code;
    ::kill(m_pid, SIGTERM);
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
        if (!running()) return m_exit_code;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ADD_FAILURE() << "fovea-server did not stop within the timeout after SIGTERM";
    ::kill(m_pid, SIGKILL);
    ::waitpid(m_pid, nullptr, 0);
    m_pid = -1;
    return -1;
}

ServerProcess::~ServerProcess() {
    if (m_pid > 0) stop();
}

std::string ServerProcess::log() const {
    std::ifstream in(m_dir / "server.log");
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

}  // namespace fovea::test
