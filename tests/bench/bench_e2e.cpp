// bench_e2e (issue 11): the user's number — from starting fovea-client to a picture on disk —
// with real fovea-server and fovea-client processes over loopback, the server's pacing standing
// in for the link. Beside it, what a user would do instead: (a) download the whole volume
// zstd-compressed at the same pace, decompress it and draw one VolPack frame; (b) fetch a
// multiscale pyramid of zstd'd 64³ chunks coarse level first, then nearest the fovea first
// (tests/bench/multiscale_pyramid.hpp), drawing the best volume at hand with VolPack.
//
//   bench_e2e [--repetitions N] [--bandwidths 1,10,100,1000] [--work DIR] [--lossless-from MBIT]
//             [--lossless-all 1] [--sets ch2,shepp512,shepp1024]
//
// The whole (lossless) stream is timed from --lossless-from Mbit/s up (default 100), and for
// ch2 only unless --lossless-all 1: the 512³ phantom's 19 M nodes take minutes on 2 cores (the
// 1024³ one's 150 M nodes are never timed whole).
//
// Times (medians over the repetitions) are from the client's fork to the file's modification
// time: process start, connect, Hello, the stream, rendering and the PNG write all count. The
// alternatives are timed in this process and favoured: their transfer is the ideal
// size · 8 / bandwidth (no TCP slow start, no process start, no file written), and (b) decodes
// and paints each chunk while the next is on the wire, so a step's picture comes
// max(transfer, decode and paint) + classify and draw after the start.
//
// (b)'s two pictures: the first (the coarsest level complete) and the one whose fovea window
// is as accurate as fovea's rate-8 picture: rate 8 holds every finest-level node whose
// 2-voxel block centre is within 16 voxels (Chebyshev) of the fovea, so the 32³ window
// [v − 16, v + 16) round the fovea voxel v is exact; (b)'s equivalent is the step at which all
// level-0 chunks meeting that window have arrived. VolPack cannot hold a 1024³ volume (its
// raw-voxel size is an int of bytes), so there (a) and (b) leave the draw out and print lower
// bounds, marked "≥".
//
// Data: ch2 (the MRIcron Colin27 brain, 181×217×181 u8), a 512³ Shepp–Logan phantom (u8) and
// a 1024³ one (u16), written by fovea-tool into the work folder once. The server's
// preprocessing cache (DATA/.fovea-cache) is built when the server starts and reused by later
// runs; it and a warm-up run are not timed: a server does it once per data set.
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
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "client/render/transfer_function.hpp"
#include "common/foveal/fovea.hpp"
#include "common/util/parallel.hpp"
#include "common/volume/volume_io.hpp"
#include "tests/bench/multiscale_pyramid.hpp"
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
        // The first start transforms every data set (minutes for 1024³ on 2 cores); later
        // starts map the cache. Wait as long as the server lives, up to an hour.
        for (int i = 0; i < 72000 && (!fs::exists(port_file) || fs::file_size(port_file) == 0);
             ++i) {
            if (waitpid(m_pid, nullptr, WNOHANG) == m_pid) break;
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
    const pid_t pid = spawn(
        {FOVEA_CLIENT_PATH, "--server", server.address(), "--dataset", dataset, "--fovea", fovea,
         "--until", until, "--bandwidth", bandwidth, "--every", "10ms", "--out", out.string()},
        out.string() + ".log");
    const int code = wait_for(pid);
    ClientRun r;
    if (code != 0) {
        std::fprintf(stderr, "bench_e2e: fovea-client exited %d; see %s.log\n", code, out.c_str());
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
    bool drawn = true;  ///< false: VolPack cannot hold the volume, decompression only
};

/// One picture of the alternative (b): the chunks (a prefix of the fetch order) and bytes it
/// needs, the milliseconds to decode and paint them into the level-0 grid (overlapped with
/// the transfer), and to classify and draw it afterwards.
struct PyramidStep {
    std::size_t chunks = 0, bytes = 0;
    double decode_ms = 0, draw_ms = 0;
    /// Milliseconds from the start to this picture at `mbit` Mbit/s on the ideal link.
    double at(double mbit) const {
        return std::max(double(bytes) * 8 / (mbit * 1e6) * 1e3, decode_ms) + draw_ms;
    }
};

struct PyramidRun {
    int levels = 0;
    std::size_t chunks = 0, bytes = 0;  ///< the whole pyramid
    PyramidStep first;                  ///< the coarsest level complete
    PyramidStep window;                 ///< the 32³ fovea window exact at level 0
    bool drawn = true;                  ///< false: VolPack cannot hold the volume, draw_ms is 0
};

constexpr std::int64_t pyramid_chunk_side = 64;
constexpr std::int64_t fovea_window_half = 16;  // the 32³ window rate 8 makes exact

/// Both alternatives, their repetitions interleaved (a, (b)'s first picture, (b)'s window
/// picture, again …) so that other work on the machine weighs on them alike.
std::pair<Download, PyramidRun> measure_alternatives(const common::Volume& volume,
                                                     const common::Position3& fovea,
                                                     int repetitions) {
    const auto raw = volume.bytes();
    std::vector<std::uint8_t> whole(ZSTD_compressBound(raw.size()));
    whole.resize(ZSTD_compress(whole.data(), whole.size(), raw.data(), raw.size(), 19));

    const bench::MultiscalePyramid pyramid(volume, pyramid_chunk_side);
    const auto order = pyramid.fetch_order({fovea[0] + 0.5, fovea[1] + 0.5, fovea[2] + 0.5});
    // Offline, as a server would store them: each chunk zstd −19 on its own.
    std::vector<std::vector<std::uint8_t>> packed(order.size());
    common::parallel_for(0, std::int64_t(order.size()), [&](std::int64_t i0, std::int64_t i1) {
        for (std::int64_t i = i0; i < i1; ++i) {
            const auto chunk = pyramid.chunk_bytes(order[std::size_t(i)]);
            auto& out = packed[std::size_t(i)];
            out.resize(ZSTD_compressBound(chunk.size()));
            out.resize(ZSTD_compress(out.data(), out.size(), chunk.data(), chunk.size(), 19));
        }
    });
    const bool drawn = bench::VolpackRenderer::holds(volume.dims());
    Download a{whole.size(), 0, drawn};
    PyramidRun run;
    run.drawn = drawn;
    run.levels = pyramid.levels();
    run.chunks = order.size();
    for (const auto& p : packed) run.bytes += p.size();

    const auto coarsest = pyramid.chunk_counts(pyramid.levels() - 1);
    run.first.chunks = std::size_t(coarsest[0] * coarsest[1] * coarsest[2]);
    bench::VoxelBox window;
    for (int k = 0; k < 3; ++k) {
        window.lo[k] = std::max<std::int64_t>(fovea[k] - fovea_window_half, 0);
        window.hi[k] = std::min<std::int64_t>(fovea[k] + fovea_window_half, volume.dims()[k]);
    }
    for (const auto& c : pyramid.chunks_meeting(0, window)) {
        const auto at = std::find(order.begin(), order.end(), c);
        run.window.chunks = std::max(run.window.chunks, std::size_t(at - order.begin()) + 1);
    }
    for (auto* step : {&run.first, &run.window}) {
        for (std::size_t i = 0; i < step->chunks; ++i) step->bytes += packed[i].size();
    }

    const auto [lo, hi] = volume.value_range();
    const double unit = std::min({volume.spacing()[0], volume.spacing()[1], volume.spacing()[2]});
    const client::BakedTransferFunction tf(
        client::TransferFunction::preset("mri-brain", lo, hi, unit), lo, hi,
        volume.type() != common::ScalarType::f32);
    const auto& d = volume.dims();
    auto draw = [&](const common::Volume& v) {
        if (!drawn) return;
        bench::VolpackRenderer vp(v, tf, static_cast<int>(d[1]), static_cast<int>(d[2]));
        vp.classify();
        vp.render();
    };
    std::vector<double> a_ms, first_decode, first_draw, window_decode, window_draw;
    auto pyramid_once = [&](std::size_t chunks, std::vector<double>& decode_ms,
                            std::vector<double>& draw_ms) {
        const auto t0 = Clock::now();
        common::Volume best(volume.dims(), volume.type(), volume.spacing());
        std::vector<std::byte> chunk;
        for (std::size_t i = 0; i < chunks; ++i) {
            chunk.resize(ZSTD_getFrameContentSize(packed[i].data(), packed[i].size()));
            ZSTD_decompress(chunk.data(), chunk.size(), packed[i].data(), packed[i].size());
            pyramid.paint(best, order[i], chunk);
        }
        const auto t1 = Clock::now();
        draw(best);
        decode_ms.push_back(ms_between(t0, t1));
        draw_ms.push_back(ms_between(t1, Clock::now()));
    };
    for (int k = 0; k < repetitions; ++k) {
        const auto t0 = Clock::now();
        // Straight into the volume: a copy more would be 2 GiB at 1024³ u16.
        common::Volume received(volume.dims(), volume.type(), volume.spacing());
        ZSTD_decompress(received.bytes().data(), received.bytes().size(), whole.data(),
                        whole.size());
        draw(received);
        a_ms.push_back(ms_between(t0, Clock::now()));
        pyramid_once(run.first.chunks, first_decode, first_draw);
        pyramid_once(run.window.chunks, window_decode, window_draw);
    }
    a.after_transfer_ms = median(a_ms);
    run.first.decode_ms = median(first_decode);
    run.first.draw_ms = median(first_draw);
    run.window.decode_ms = median(window_decode);
    run.window.draw_ms = median(window_draw);
    return {a, run};
}

struct Dataset {
    std::string name, fovea;
    fs::path file;
    bool lossless = true;  ///< time the whole stream too
};

/// The 1, 5 and 15 minute load averages, as /proc/loadavg gives them.
std::string load_average() {
    std::string text = slurp("/proc/loadavg");
    std::istringstream in(text);
    std::string one, five, fifteen;
    in >> one >> five >> fifteen;
    return one + " " + five + " " + fifteen;
}

/// Writes `spec` (a phantom) to `file` with fovea-tool unless it is there already.
bool make_phantom_file(const std::string& spec, const std::string& type, const fs::path& file) {
    if (fs::exists(file)) return true;
    const std::string cmd = std::string(FOVEA_TOOL_PATH) + " convert " + spec + " --type " + type +
                            " --out " + file.string() + " >/dev/null";
    if (std::system(cmd.c_str()) == 0) return true;
    std::fprintf(stderr, "bench_e2e: cannot write %s\n", file.c_str());
    return false;
}

}  // namespace

int run(int argc, char** argv) {
    int repetitions = 3;
    std::vector<double> bandwidths{1, 10, 100, 1000};
    double lossless_from = 100;  // Mbit/s: slower links take minutes for the whole stream
    bool lossless_all = false;
    // The 1024³ set adds ≈ 2 GiB of source, a 4 GiB server cache and minutes of VolPack.
    std::set<std::string> chosen{"ch2", "shepp512", "shepp1024"};
    fs::path work = fs::path(FOVEA_SOURCE_DIR) / "out" / "bench-e2e";
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string key = argv[i], value = argv[i + 1];
        if (key == "--repetitions") {
            repetitions = std::max(1, std::atoi(value.c_str()));
        } else if (key == "--bandwidths") {
            bandwidths.clear();
            std::stringstream s(value);
            for (std::string item; std::getline(s, item, ',');)
                bandwidths.push_back(std::stod(item));
        } else if (key == "--work") {
            work = value;
        } else if (key == "--lossless-from") {
            lossless_from = std::stod(value);
        } else if (key == "--lossless-all") {
            lossless_all = value == "1";
        } else if (key == "--sets") {
            chosen.clear();
            std::stringstream s(value);
            for (std::string item; std::getline(s, item, ',');) chosen.insert(item);
        } else {
            std::fprintf(stderr, "bench_e2e: unknown option %s\n", key.c_str());
            return 2;
        }
    }
    const fs::path data = work / "data";
    fs::create_directories(data);
    // The server serves every file in the folder, so a set not chosen waits in work/unused.
    auto place = [&](const std::string& file, bool wanted) {
        const fs::path in = data / file, out = work / "unused" / file;
        fs::create_directories(out.parent_path());
        if (wanted && !fs::exists(in) && fs::exists(out)) fs::rename(out, in);
        if (!wanted && fs::exists(in)) fs::rename(in, out);
    };
    const fs::path ch2 = fs::path(FOVEA_DATASETS_DIR) / "ch2.nii.gz";
    std::vector<Dataset> sets;
    place("ch2.nii.gz", chosen.count("ch2") > 0);
    if (!chosen.count("ch2")) {
    } else if (fs::exists(ch2)) {
        if (!fs::exists(data / "ch2.nii.gz")) fs::create_symlink(ch2, data / "ch2.nii.gz");
        sets.push_back({"ch2", "90,108,90", data / "ch2.nii.gz"});
    } else {
        std::fprintf(stderr, "bench_e2e: %s missing (scripts/fetch-datasets.sh): ch2 skipped\n",
                     ch2.c_str());
    }
    place("shepp512.nrrd", chosen.count("shepp512") > 0);
    if (chosen.count("shepp512")) {
        if (!make_phantom_file("phantom:shepp-logan:512", "u8", data / "shepp512.nrrd")) return 1;
        sets.push_back({"shepp512", "256,256,256", data / "shepp512.nrrd", lossless_all});
    }
    place("shepp1024.nrrd", chosen.count("shepp1024") > 0);
    if (chosen.count("shepp1024")) {
        if (!make_phantom_file("phantom:shepp-logan:1024", "u16", data / "shepp1024.nrrd")) return 1;
        sets.push_back({"shepp1024", "512,512,512", data / "shepp1024.nrrd", false});
    }

    const std::string load_at_start = load_average();
    Server server(data, work);
    for (const auto& d : sets) {  // builds the server's cache; not timed
        run_client(server, d.name, d.fovea, "rate=1", "1G", work / "warmup");
    }

    std::printf(
        "| data set | Mbit/s | first picture ms | rate-8 picture ms | rate-16 ms | "
        "lossless ms | (a) zstd download + VolPack ms | (a) / rate-8 | (b) pyramid first "
        "picture ms | (b) fovea window exact ms | (b) / rate-8 | rate-8 private MB "
        "| lossless private MB (RSS) |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    // For scripts/plot-bench.sh: one gnuplot block a data set (`# set NAME` above it), and the
    // same rows as CSV.
    std::ofstream dat(work / "e2e.dat"), csv(work / "e2e.csv");
    dat << "# bench_e2e: milliseconds from the start to each picture (-1: not timed)\n";
    csv << "set,mbit,first_ms,rate8_ms,rate16_ms,lossless_ms,a_ms,b_first_ms,b_window_ms,"
           "rate8_private_mb\n";
    std::vector<std::string> notes;
    for (const auto& d : sets) {
        const common::Volume volume = common::load_volume(d.file.string());
        const auto [a, b] =
            measure_alternatives(volume, common::parse_voxel(d.fovea, "fovea"), repetitions);
        // Without VolPack's classify and frame, (a) and (b) are lower bounds: "≥" in the table.
        const bool drawn = a.drawn && b.drawn;
        std::uint64_t rate8_bytes = 0, rate16_bytes = 0;
        const char* bound = drawn ? "" : "≥";
        dat << "# set " << d.name
            << (drawn ? "" : " ((a), (b): lower bounds)") << "\n"
            << "# mbit first rate8 rate16 lossless a b_first b_window\n";
        for (const double mbit : bandwidths) {
            const std::string bw = std::to_string(static_cast<long long>(mbit * 1e6));
            std::vector<double> first, rate8, rate16, lossless, private8, private_all, rss_all;
            for (int k = 0; k < repetitions; ++k) {
                const auto r8 = run_client(server, d.name, d.fovea, "rate=8", bw, work / "run");
                first.push_back(r8.first_picture_ms);
                rate8.push_back(r8.final_ms);
                private8.push_back(r8.private_mb);
                const auto r16 = run_client(server, d.name, d.fovea, "rate=16", bw, work / "run");
                rate16.push_back(r16.final_ms);
                // The same at every bandwidth and repetition (the order is deterministic).
                rate8_bytes = r8.bytes;
                rate16_bytes = r16.bytes;
                if (d.lossless && mbit >= lossless_from) {
                    const auto all = run_client(server, d.name, d.fovea, "done", bw, work / "run");
                    lossless.push_back(all.final_ms);
                    private_all.push_back(all.private_mb);
                    rss_all.push_back(all.rss_mb);
                }
            }
            const double download_ms = double(a.compressed_bytes) * 8 / (mbit * 1e6) * 1e3;
            const double a_ms = download_ms + a.after_transfer_ms;
            const double b_first = b.first.at(mbit), b_window = b.window.at(mbit);
            char lossless_text[64] = "—", memory_text[64] = "—";
            if (!lossless.empty()) {
                std::snprintf(lossless_text, sizeof lossless_text, "%.0f", median(lossless));
                std::snprintf(memory_text, sizeof memory_text, "%.1f (%.1f)", median(private_all),
                              median(rss_all));
            }
            std::printf(
                "| %s | %g | %.0f | %.0f | %.0f | %s | %s%.0f | %s%.1f× | %s%.0f | %s%.0f | "
                "%s%.1f× | %.1f | %s |\n",
                d.name.c_str(), mbit, median(first), median(rate8), median(rate16), lossless_text,
                bound, a_ms, bound, a_ms / median(rate8), bound, b_first, bound, b_window, bound,
                b_window / median(rate8), median(private8), memory_text);
            std::fflush(stdout);
            const double lossless_ms = lossless.empty() ? -1 : median(lossless);
            dat << mbit << " " << median(first) << " " << median(rate8) << " " << median(rate16)
                << " " << lossless_ms << " " << a_ms << " " << b_first << " " << b_window << "\n";
            csv << d.name << "," << mbit << "," << median(first) << "," << median(rate8) << ","
                << median(rate16) << "," << lossless_ms << "," << a_ms << "," << b_first << ","
                << b_window << "," << median(private8) << "\n";
        }
        dat << "\n\n";
        char note[1024];
        std::snprintf(note, sizeof note,
                      "%s: fovea's rate 8 %llu bytes on the wire, rate 16 %llu; (a) %zu bytes zstd "
                      "−19, %.0f ms to decompress%s; "
                      "(b) %d levels, %zu chunks, %zu bytes in all; first picture %zu chunks, "
                      "%zu bytes, %.0f ms to decode and paint, %.0f ms to classify and draw; "
                      "fovea window exact after %zu chunks, %zu bytes, %.0f + %.0f ms",
                      d.name.c_str(), static_cast<unsigned long long>(rate8_bytes),
                      static_cast<unsigned long long>(rate16_bytes), a.compressed_bytes,
                      a.after_transfer_ms, drawn ? ", classify and draw" : " (no VolPack: too big)",
                      b.levels, b.chunks, b.bytes, b.first.chunks, b.first.bytes, b.first.decode_ms,
                      b.first.draw_ms, b.window.chunks, b.window.bytes, b.window.decode_ms,
                      b.window.draw_ms);
        notes.push_back(note);
    }
    std::printf("\n");
    for (const auto& n : notes) std::printf("%s\n", n.c_str());
    // Other work on a small machine moves these figures by tens of per cent: say how busy it was.
    std::printf("load average at the start: %s; at the end: %s\n", load_at_start.c_str(),
                load_average().c_str());
    return 0;
}

int main(int argc, char** argv) {
    // Caught, so that the stack unwinds and ~Server stops the server process.
    try {
        return run(argc, argv);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_e2e: %s\n", e.what());
        return 1;
    }
}
