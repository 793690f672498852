// bench_e2e (issue 11): the user's number — from starting fovea-client to a picture on disk —
// with real fovea-server and fovea-client processes over loopback, the server's pacing standing
// in for the link. Beside it, what a user would do instead: (a) download the whole volume
// zstd-compressed at the same pace, decompress it and draw one VolPack frame.
//
//   bench_e2e [--repetitions N] [--bandwidths 1,10,100,1000] [--work DIR] [--lossless-from MBIT]
//             [--lossless-all 1]
//
// The whole (lossless) stream is timed from --lossless-from Mbit/s up (default 100), and for
// ch2 only unless --lossless-all 1: the 512³ phantom's 19 M nodes take minutes on 2 cores.
//
// Times (medians over the repetitions) are from the client's fork to the file's modification
// time: process start, connect, Hello, the stream, rendering and the PNG write all count. The
// alternative (a) is timed in this process and favoured: its transfer is the ideal
// size · 8 / bandwidth (no TCP slow start, no process start, no file written).
//
// Data: ch2 (the MRIcron Colin27 brain, 181×217×181 u8) and a 512³ Shepp–Logan phantom (u8,
// written by fovea-tool into the work folder once). The server's preprocessing cache is built
// by a warm-up run and not timed: a server does it once per data set.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "client/render/transfer_function.hpp"
#include "common/volume/volume_io.hpp"
#include "tests/bench/volpack_renderer.hpp"

namespace fs = std::filesystem;
using namespace fovea;
using Clock = std::chrono::steady_clock;

namespace {

double ms_between(Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
}

double median(std::vector<double> v) {
    if (v.empty()) return -1;
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

/// Forks and execs `args`; stdout and stderr go to `log`. Returns the child's pid.
pid_t spawn(const std::vector<std::string>& args, const fs::path& log) {
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    const pid_t pid = fork();
    if (pid == 0) {
        const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0) {
            dup2(fd, 1);
            dup2(fd, 2);
        }
        execv(argv[0], argv.data());
        _exit(127);
    }
    return pid;
}

int wait_for(pid_t pid) {
    int status = 0;
    waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

/// Milliseconds from `start` (the wall clock at fork) to the file's last write.
double written_ms(const fs::path& file, std::chrono::system_clock::time_point start) {
    const auto t = std::chrono::file_clock::to_sys(fs::last_write_time(file));
    return std::chrono::duration<double, std::milli>(t - start).count();
}

struct ClientRun {
    double first_picture_ms = -1;  ///< the earliest picture written
    double final_ms = -1;          ///< final.png: everything the run asked for
    double private_mb = -1, rss_mb = -1;
    std::uint64_t nodes = 0, bytes = 0;
};

class Server {
  public:
    Server(const fs::path& data, const fs::path& work) {
        const fs::path port_file = work / "server.port";
        fs::remove(port_file);
        m_pid = spawn({FOVEA_SERVER_PATH, "--data", data.string(), "--port", "0", "--port-file",
                       port_file.string(), "--max-per-address", "0"},
                      work / "server.log");
        for (int i = 0; i < 600 && (!fs::exists(port_file) || fs::file_size(port_file) == 0); ++i) {
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
        std::string port = slurp(port_file);
        while (!port.empty() && (port.back() == '\n' || port.back() == ' ')) port.pop_back();
        if (port.empty()) {
            std::fprintf(stderr, "bench_e2e: fovea-server did not start; see %s\n",
                         (work / "server.log").c_str());
            std::exit(1);
        }
        m_address = "127.0.0.1:" + port;
    }
    ~Server() {
        kill(m_pid, SIGTERM);
        wait_for(m_pid);
    }
    const std::string& address() const { return m_address; }

  private:
    pid_t m_pid = -1;
    std::string m_address;
};

ClientRun run_client(const Server& server, const std::string& dataset, const std::string& fovea,
                     const std::string& until, const std::string& bandwidth, const fs::path& out) {
    fs::remove_all(out);
    const auto start_wall = std::chrono::system_clock::now();
    const pid_t pid = spawn({FOVEA_CLIENT_PATH, "--server", server.address(), "--dataset",
                             dataset, "--fovea", fovea, "--until", until, "--bandwidth",
                             bandwidth, "--every", "10ms", "--out", out.string()},
                            out.string() + ".log");
    const int code = wait_for(pid);
    ClientRun r;
    if (code != 0) {
        std::fprintf(stderr, "bench_e2e: fovea-client exited %d; see %s.log\n", code,
                     out.c_str());
        return r;
    }
    for (const auto& e : fs::directory_iterator(out)) {
        if (e.path().extension() != ".png") continue;
        const double t = written_ms(e.path(), start_wall);
        if (r.first_picture_ms < 0 || t < r.first_picture_ms) r.first_picture_ms = t;
    }
    r.final_ms = written_ms(out / "final.png", start_wall);
    const auto frames = nlohmann::json::parse(slurp(out / "frames.json"));
    const auto& last = frames.back();
    r.nodes = last["nodes"];
    r.bytes = last["bytes_wire"];
    if (last.contains("memory")) {
        r.private_mb = last["memory"]["private_bytes"].get<double>() / 1e6;
        r.rss_mb = last["memory"]["rss_bytes"].get<double>() / 1e6;
    }
    return r;
}

/// The alternative (a) apart from its transfer: bytes on the wire, and the milliseconds to
/// decompress, classify and draw one frame after the last byte arrives.
struct Download {
    std::size_t compressed_bytes = 0;
    double after_transfer_ms = 0;
};

Download measure_download(const common::Volume& volume, int repetitions) {
    const auto raw = volume.bytes();
    std::vector<std::uint8_t> packed(ZSTD_compressBound(raw.size()));
    packed.resize(ZSTD_compress(packed.data(), packed.size(), raw.data(), raw.size(), 19));
    const auto [lo, hi] = volume.value_range();
    const double unit = std::min({volume.spacing()[0], volume.spacing()[1], volume.spacing()[2]});
    const client::BakedTransferFunction tf(client::TransferFunction::preset("mri-brain", lo, hi, unit),
                                           lo, hi, volume.type() != common::ScalarType::f32);
    std::vector<double> times;
    for (int k = 0; k < repetitions; ++k) {
        const auto t0 = Clock::now();
        std::vector<std::uint8_t> unpacked(raw.size());
        ZSTD_decompress(unpacked.data(), unpacked.size(), packed.data(), packed.size());
        common::Volume received(volume.dims(), volume.type(), volume.spacing());
        std::memcpy(received.bytes().data(), unpacked.data(), unpacked.size());
        const auto& d = volume.dims();
        bench::VolpackRenderer vp(received, tf, static_cast<int>(d[1]), static_cast<int>(d[2]));
        vp.classify();
        vp.render();
        times.push_back(ms_between(t0, Clock::now()));
    }
    return {packed.size(), median(times)};
}

struct Dataset {
    std::string name, fovea;
    fs::path file;
    bool lossless = true;  ///< time the whole stream too
};

}  // namespace

int main(int argc, char** argv) {
    int repetitions = 3;
    std::vector<double> bandwidths{1, 10, 100, 1000};
    double lossless_from = 100;  // Mbit/s: slower links take minutes for the whole stream
    bool lossless_all = false;
    fs::path work = fs::path(FOVEA_SOURCE_DIR) / "out" / "bench-e2e";
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string key = argv[i], value = argv[i + 1];
        if (key == "--repetitions") {
            repetitions = std::max(1, std::atoi(value.c_str()));
        } else if (key == "--bandwidths") {
            bandwidths.clear();
            std::stringstream s(value);
            for (std::string item; std::getline(s, item, ',');) bandwidths.push_back(std::stod(item));
        } else if (key == "--work") {
            work = value;
        } else if (key == "--lossless-from") {
            lossless_from = std::stod(value);
        } else if (key == "--lossless-all") {
            lossless_all = value == "1";
        } else {
            std::fprintf(stderr, "bench_e2e: unknown option %s\n", key.c_str());
            return 2;
        }
    }
    const fs::path data = work / "data";
    fs::create_directories(data);
    const fs::path ch2 = fs::path(FOVEA_DATASETS_DIR) / "ch2.nii.gz";
    std::vector<Dataset> sets;
    if (fs::exists(ch2)) {
        if (!fs::exists(data / "ch2.nii.gz")) fs::create_symlink(ch2, data / "ch2.nii.gz");
        sets.push_back({"ch2", "90,108,90", data / "ch2.nii.gz"});
    } else {
        std::fprintf(stderr, "bench_e2e: %s missing (scripts/fetch-datasets.sh): ch2 skipped\n",
                     ch2.c_str());
    }
    const fs::path phantom = data / "shepp512.nrrd";
    if (!fs::exists(phantom)) {
        const std::string cmd = std::string(FOVEA_TOOL_PATH) +
                                " foveate phantom:shepp-logan:512 --fovea 0,0,0 --rate inf --out " +
                                phantom.string() + " >/dev/null";
        if (std::system(cmd.c_str()) != 0) {
            std::fprintf(stderr, "bench_e2e: cannot write %s\n", phantom.c_str());
            return 1;
        }
    }
    sets.push_back({"shepp512", "256,256,256", phantom, lossless_all});

    Server server(data, work);
    for (const auto& d : sets) {  // builds the server's cache; not timed
        run_client(server, d.name, d.fovea, "rate=1", "1G", work / "warmup");
    }

    std::printf("| data set | Mbit/s | first picture ms | rate-8 picture ms | rate-16 ms | "
                "lossless ms | (a) zstd download + VolPack ms | (a) / rate-8 | rate-8 private MB "
                "| lossless private MB (RSS) |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for (const auto& d : sets) {
        const common::Volume volume = common::load_volume(d.file.string());
        const Download a = measure_download(volume, repetitions);
        for (const double mbit : bandwidths) {
            const std::string bw = std::to_string(static_cast<long long>(mbit * 1e6));
            std::vector<double> first, rate8, rate16, lossless, private8, private_all, rss_all;
            for (int k = 0; k < repetitions; ++k) {
                const auto r8 = run_client(server, d.name, d.fovea, "rate=8", bw, work / "run");
                first.push_back(r8.first_picture_ms);
                rate8.push_back(r8.final_ms);
                private8.push_back(r8.private_mb);
                rate16.push_back(
                    run_client(server, d.name, d.fovea, "rate=16", bw, work / "run").final_ms);
                if (d.lossless && mbit >= lossless_from) {
                    const auto all = run_client(server, d.name, d.fovea, "done", bw, work / "run");
                    lossless.push_back(all.final_ms);
                    private_all.push_back(all.private_mb);
                    rss_all.push_back(all.rss_mb);
                }
            }
            const double download_ms = double(a.compressed_bytes) * 8 / (mbit * 1e6) * 1e3;
            const double a_ms = download_ms + a.after_transfer_ms;
            char lossless_text[64] = "—", memory_text[64] = "—";
            if (!lossless.empty()) {
                std::snprintf(lossless_text, sizeof lossless_text, "%.0f", median(lossless));
                std::snprintf(memory_text, sizeof memory_text, "%.1f (%.1f)", median(private_all),
                              median(rss_all));
            }
            std::printf("| %s | %g | %.0f | %.0f | %.0f | %s | %.0f | %.1f× | %.1f | %s |\n",
                        d.name.c_str(), mbit, median(first), median(rate8), median(rate16),
                        lossless_text, a_ms, a_ms / median(rate8), median(private8), memory_text);
            std::fflush(stdout);
        }
        std::printf("| %s | (a): %zu bytes zstd −19, %.0f ms to decompress, classify and draw |  |  |  |  |  |  |  |  |\n",
                    d.name.c_str(), a.compressed_bytes, a.after_transfer_ms);
    }
    return 0;
}
