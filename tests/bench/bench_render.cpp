// Render figures (issue 4; thesis Fig. 2.10 a and c and its comparison table), printed as
// Markdown tables: frame time of thick rays, the straightforward method and VolPack against
// the rate r0 and against the data width, views along +x, every renderer at the same image
// size and with the same transfer function. Run on demand, never as a test; medians of
// repetitions. scripts/plot-bench.sh draws the figures from --plots.
//
//   bench_render [--repetitions N] [--plots DIR] [--images DIR] [--max-width N]
//
// What is timed, per frame:
//   thick rays       render_thick_rays on the held octree (the client builds the octree as
//                    nodes arrive, so its build is shown apart, for the whole held set);
//   straightforward  the full-grid inverse transform of what is held plus voxel-by-voxel ray
//                    casting and the output image (trace_straightforward + finish_image);
//   VolPack          vpRenderClassifiedVolume on the held volume, voxel for voxel; its
//                    preprocessing (vpClassifyVolume) is shown apart — a streaming client would
//                    pay it again whenever nodes arrive.
// Thick rays and the straightforward method use both cores; VolPack is single-threaded.
//
// Frames are timed in steady state: the allocator is told to keep freed memory (mallopt, no
// mmap, no trimming), so a buffer a renderer allocates every frame (the thick rays' column
// image, VolPack's work buffers) is reused warm instead of page-faulting anew. On this machine
// class a fresh 17 MB mapping costs more than a whole thick-ray frame at 512³, and whether glibc
// hands one out depends on what was freed before — noise, not the method. (The big grids go
// through LargeVector's populated mmap either way.)
//
// --plots DIR writes render_vs_rate.dat and render_vs_width.dat for scripts/plot-bench.sh;
// --images DIR writes each renderer's picture of every measured case as PNG.

#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "client/io/image_io.hpp"
#include "client/render/reference_renderers.hpp"
#include "client/render/thick_ray_renderer.hpp"
#include "client/render/transfer_function.hpp"
#include "client/render/view.hpp"
#include "client/store/super_voxel_octree.hpp"
#include "common/foveal/fovea.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/volume/phantom.hpp"
#include "common/volume/volume_io.hpp"
#include "common/wavelet/wavelet_volume.hpp"
#include "tests/bench/volpack_renderer.hpp"

namespace {

using namespace fovea;
using Clock = std::chrono::steady_clock;
using Coefficient = std::int32_t;

constexpr int image_size = 512;  // longer side of every image, pixels
constexpr double rate_infinity = INFINITY;

struct Options {
    int repetitions = 3;
    int thick_repetitions = 15;  // thick frames are short: more of them steady the median
    std::int64_t max_width = 512;
    std::optional<std::filesystem::path> plots, images;
};

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    if (v.empty()) return 0;
    const std::size_t h = v.size() / 2;
    return v.size() % 2 == 1 ? v[h] : 0.5 * (v[h - 1] + v[h]);
}

double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

std::string rate_text(double rate) {
    if (std::isinf(rate)) return "∞";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", rate);
    return buf;
}

// A file-name-safe form of a case, for --images.
std::string case_name(const std::string& dataset, double rate) {
    return dataset + "_r" + (std::isinf(rate) ? std::string("inf") : rate_text(rate));
}

/// A data set as the benchmark uses it: the source volume, its transform, the transfer function
/// and the fovea (the centre voxel).
struct DataSet {
    std::string name;
    common::Volume volume;
    common::WaveletVolume<Coefficient> wavelets;
    std::optional<client::BakedTransferFunction> tf;
    common::Position3 fovea{0, 0, 0};
};

DataSet load_data_set(const std::string& name, const std::string& source) {
    DataSet d;
    d.name = name;
    d.volume = common::load_volume(source);
    if (!common::is_integer(d.volume.type())) {
        throw std::runtime_error(name + ": the benchmark takes integer volumes");
    }
    d.wavelets = common::WaveletVolume<Coefficient>::forward(d.volume);
    const auto [lo, hi] = d.volume.value_range();
    const auto& sp = d.volume.spacing();
    // The opacity unit is the smallest voxel spacing, the client's default (issue 4).
    const double unit = std::min({sp[0], sp[1], sp[2]});
    d.tf.emplace(client::TransferFunction::preset("mri-brain", lo, hi, unit), lo, hi, true);
    const auto& n = d.volume.dims();
    d.fovea = {n[0] / 2, n[1] / 2, n[2] / 2};
    return d;
}

/// What a client holds after streaming the rate-r set about the fovea.
struct Held {
    std::vector<Coefficient> approximation;
    common::NodeSet<Coefficient> nodes;
    client::SuperVoxelOctree<Coefficient> octree;
    double octree_build_ms = 0;  ///< constructing the octree and applying every node
    std::uint64_t super_voxels = 0;
};

Held hold(const DataSet& d, double rate) {
    Held h;
    const auto& wv = d.wavelets;
    h.approximation.assign(wv.approximation().begin(), wv.approximation().end());
    common::FovealScheduler<3> scheduler(common::volume_level_grid(wv.layout()),
                                         common::fovea_from_voxel(d.fovea), rate);
    std::vector<common::ScheduledNode<3>> order;
    while (scheduler.next(order, 1 << 16) > 0) {
    }
    std::vector<std::array<Coefficient, 7>> details(order.size());
    for (std::size_t i = 0; i < order.size(); ++i) {
        details[i] = wv.node({order[i].level, order[i].position});
    }
    // Only the octree's own work is timed: the details would arrive decoded from the network.
    const auto t0 = Clock::now();
    h.octree = client::SuperVoxelOctree<Coefficient>(wv.header(), h.approximation);
    for (std::size_t i = 0; i < order.size(); ++i) {
        h.octree.apply({order[i].level, order[i].position}, details[i]);
    }
    h.octree_build_ms = ms_since(t0);
    h.nodes.reserve(order.size());
    for (std::size_t i = 0; i < order.size(); ++i) {
        h.nodes.insert({order[i].level, order[i].position}, details[i]);
    }
    h.octree.for_each_leaf(
        [&](int, const common::Position3&, std::int64_t, Coefficient) { ++h.super_voxels; });
    return h;
}

/// One measured case: a data set at a rate.
struct Row {
    std::string dataset;
    common::Dims3 dims{0, 0, 0};
    double rate = 0;
    std::uint64_t nodes = 0, super_voxels = 0, visits = 0;
    double octree_ms = 0, thick_ms = 0, straight_ms = 0;
    double volpack_ms = 0, volpack_classify_ms = 0;
    double volpack_exhaustive_ms = 0;  ///< a VolPack frame without early ray termination
    double straight_error = 0;         ///< max channel difference, thick vs straightforward image
    double volpack_error = 0;          ///< mean channel difference, thick vs VolPack image
};

double max_difference(const client::Image& a, const client::Image& b) {
    double worst = 0;
    for (std::size_t i = 0; i < a.rgb.size(); ++i) {
        worst = std::max(worst, double(std::abs(a.rgb[i] - b.rgb[i])));
    }
    return worst;
}

double mean_difference(const client::Image& a, const client::Image& b) {
    if (a.rgb.size() != b.rgb.size() || a.rgb.empty()) return NAN;
    double sum = 0;
    for (std::size_t i = 0; i < a.rgb.size(); ++i) sum += std::abs(a.rgb[i] - b.rgb[i]);
    return sum / double(a.rgb.size());
}

Row measure(const DataSet& d, double rate, const Options& opt) {
    std::fprintf(stderr, "  %s rate %s ...\n", d.name.c_str(), rate_text(rate).c_str());
    const Held h = hold(d, rate);
    Row row;
    row.dataset = d.name;
    row.dims = d.volume.dims();
    row.rate = rate;
    row.nodes = h.nodes.size();
    row.super_voxels = h.super_voxels;
    row.octree_ms = h.octree_build_ms;

    client::RenderSettings settings;
    settings.index_view = client::ViewAxis::pos_x;
    settings.size = image_size;
    const auto gamma = common::fovea_from_voxel(d.fovea);
    const client::ViewGeometry geometry(d.volume.dims(), d.volume.spacing(), settings.index_view,
                                        settings.size);

    // Thick rays: one frame to warm the caches and the thread pool, then the timed ones.
    client::RenderStats stats;
    client::Image thick = client::render_thick_rays(h.octree, *d.tf, settings, gamma, &stats);
    row.visits = stats.visits;
    std::vector<double> times;
    for (int i = 0; i < opt.thick_repetitions; ++i) {
        const auto t0 = Clock::now();
        thick = client::render_thick_rays(h.octree, *d.tf, settings, gamma);
        times.push_back(ms_since(t0));
    }
    row.thick_ms = median(times);

    times.clear();
    client::Image straight;
    for (int i = 0; i < opt.repetitions; ++i) {
        const auto t0 = Clock::now();
        const client::ColumnImage columns = client::trace_straightforward<Coefficient>(
            d.wavelets.header(), h.approximation, h.nodes, h.octree, *d.tf, settings, gamma);
        straight = client::finish_image(columns, geometry, settings);
        times.push_back(ms_since(t0));
    }
    row.straight_ms = median(times);
    row.straight_error = max_difference(thick, straight);

    // VolPack draws the held volume voxel for voxel, so all three show the same data.
    client::Image volpack;
    {
        const common::Volume held_volume = h.octree.rasterize();
        bench::VolpackRenderer vp(held_volume, *d.tf, geometry.width(), geometry.height());
        row.volpack_classify_ms = vp.classify();
        times.clear();
        for (int i = 0; i < opt.repetitions; ++i) times.push_back(vp.render());
        row.volpack_ms = median(times);
        volpack = vp.image();
        // The same frame with early ray termination off, as thick rays have none: shows how
        // much of VolPack's speed comes from stopping at 95 % opacity.
        vp.set_max_ray_opacity(1.0);
        times.clear();
        for (int i = 0; i < opt.repetitions; ++i) times.push_back(vp.render());
        row.volpack_exhaustive_ms = median(times);
    }
    row.volpack_error = mean_difference(thick, volpack);

    if (opt.images) {
        const std::string base = (*opt.images / case_name(d.name, rate)).string();
        client::write_image(thick, base + "_thick.png");
        client::write_image(straight, base + "_straightforward.png");
        client::write_image(volpack, base + "_volpack.png");
    }
    return row;
}

std::string dims_text(const common::Dims3& n) {
    return std::to_string(n[0]) + "×" + std::to_string(n[1]) + "×" + std::to_string(n[2]);
}

void print_rate_table(const std::vector<Row>& rows) {
    std::printf(
        "\n## Render time against the rate r0 (view +x, %d px, median ms; thesis Fig. 2.10 a)\n\n",
        image_size);
    std::printf(
        "| data set | r0 | nodes | super-voxels | thick-ray visits | octree build ms | thick rays "
        "ms | straightforward ms | VolPack frame ms | VolPack classify ms | straightforward / "
        "thick | VolPack / thick |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (const Row& r : rows) {
        std::printf(
            "| %s | %s | %llu | %llu | %llu | %.1f | %.2f | %.0f | %.0f | %.0f | %.0f× | %.1f× |\n",
            r.dataset.c_str(), rate_text(r.rate).c_str(), (unsigned long long)r.nodes,
            (unsigned long long)r.super_voxels, (unsigned long long)r.visits, r.octree_ms,
            r.thick_ms, r.straight_ms, r.volpack_ms, r.volpack_classify_ms,
            r.straight_ms / r.thick_ms, r.volpack_ms / r.thick_ms);
    }
}

void print_width_table(const std::vector<Row>& rows, double rate) {
    std::printf(
        "\n## Render time against the data width n (Shepp–Logan n³, r0 = %s, view +x, %d px, "
        "median ms; thesis Fig. 2.10 c)\n\n",
        rate_text(rate).c_str(), image_size);
    std::printf(
        "| n | nodes | super-voxels | thick-ray visits | octree build ms | thick rays ms | "
        "straightforward ms | VolPack frame ms | VolPack frame, no early termination ms | "
        "VolPack classify ms | straightforward / thick | VolPack / thick |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (const Row& r : rows) {
        std::printf(
            "| %lld | %llu | %llu | %llu | %.1f | %.2f | %.0f | %.0f | %.0f | %.0f | %.0f× | %.1f× "
            "|\n",
            (long long)r.dims[0], (unsigned long long)r.nodes, (unsigned long long)r.super_voxels,
            (unsigned long long)r.visits, r.octree_ms, r.thick_ms, r.straight_ms, r.volpack_ms,
            r.volpack_exhaustive_ms, r.volpack_classify_ms, r.straight_ms / r.thick_ms,
            r.volpack_ms / r.thick_ms);
    }
}

void print_comparison_table(const std::vector<Row>& rows) {
    std::printf(
        "\n## Thick rays, the straightforward method and VolPack (view +x, %d px, median ms; "
        "the thesis's comparison table)\n\n",
        image_size);
    std::printf(
        "| data set | dims | rate | super-voxels | thick rays ms | straightforward ms | VolPack "
        "frame "
        "ms | VolPack frame, no early termination ms | VolPack preprocessing ms | thick vs "
        "straightforward max Δ | thick vs VolPack mean Δ |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (const Row& r : rows) {
        std::printf("| %s | %s | %s | %llu | %.2f | %.0f | %.0f | %.0f | %.0f | %.1g | %.3f |\n",
                    r.dataset.c_str(), dims_text(r.dims).c_str(), rate_text(r.rate).c_str(),
                    (unsigned long long)r.super_voxels, r.thick_ms, r.straight_ms, r.volpack_ms,
                    r.volpack_exhaustive_ms, r.volpack_classify_ms, r.straight_error,
                    r.volpack_error);
    }
}

void print_goals(const std::vector<Row>& width_rows) {
    if (width_rows.empty()) return;
    const Row& big = width_rows.back();
    const Row& small = width_rows.front();
    const double vs_straight = big.straight_ms / big.thick_ms;
    const double vs_volpack = big.volpack_ms / big.thick_ms;
    std::printf("\n## Goals (issue 4), at %s, r0 = %s, %d px\n\n", dims_text(big.dims).c_str(),
                rate_text(big.rate).c_str(), image_size);
    std::printf("| goal | measured | met |\n|---|---|---|\n");
    std::printf("| thick rays ≥ 50× faster than straightforward | %.0f× | %s |\n", vs_straight,
                vs_straight >= 50 ? "yes" : "no");
    std::printf("| thick rays ≥ 10× faster than a VolPack frame | %.1f× | %s |\n", vs_volpack,
                vs_volpack >= 10 ? "yes" : "no");
    std::printf(
        "| thick-ray time nearly flat in n | %.2f ms at %lld³ → %.2f ms at %lld³ (%.2f×; visits "
        "%.2f×) | — |\n",
        small.thick_ms, (long long)small.dims[0], big.thick_ms, (long long)big.dims[0],
        big.thick_ms / small.thick_ms, double(big.visits) / double(small.visits));
}

void write_plot_data(const std::filesystem::path& dir, const std::vector<Row>& rate_rows,
                     const std::vector<Row>& width_rows) {
    std::filesystem::create_directories(dir);
    {
        // One gnuplot data block per data set (blocks separated by two blank lines).
        std::ofstream f(dir / "render_vs_rate.dat");
        std::string current;
        for (const Row& r : rate_rows) {
            if (r.dataset != current) {
                if (!current.empty()) f << "\n\n";
                current = r.dataset;
                f << "# " << r.dataset << " " << dims_text(r.dims)
                  << "\n# r0 thick_ms straightforward_ms volpack_frame_ms volpack_classify_ms "
                     "visits\n";
            }
            f << r.rate << " " << r.thick_ms << " " << r.straight_ms << " " << r.volpack_ms << " "
              << r.volpack_classify_ms << " " << r.visits << "\n";
        }
    }
    {
        std::ofstream f(dir / "render_vs_width.dat");
        f << "# Shepp-Logan n^3, r0 = " << (width_rows.empty() ? 0 : width_rows[0].rate)
          << "\n# n thick_ms straightforward_ms volpack_frame_ms volpack_classify_ms visits\n";
        for (const Row& r : width_rows) {
            f << r.dims[0] << " " << r.thick_ms << " " << r.straight_ms << " " << r.volpack_ms
              << " " << r.volpack_classify_ms << " " << r.visits << "\n";
        }
    }
}

std::string first_line_of(const char* path, const std::string& key) {
    std::ifstream f(path);
    std::string line;
    while (std::getline(f, line)) {
        if (key.empty() || line.rfind(key, 0) == 0) {
            const std::size_t colon = line.find(':');
            return key.empty() || colon == std::string::npos ? line : line.substr(colon + 2);
        }
    }
    return "?";
}

// Timings are only comparable on one machine in one state: say which, and how busy it was.
void print_machine_note(const char* when) {
    const std::time_t now = std::time(nullptr);
    char date[32];
    std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
    std::printf("%s: %u cores, %s, %s, load average %s\n", when,
                std::thread::hardware_concurrency(),
                first_line_of("/proc/cpuinfo", "model name").c_str(), date,
                first_line_of("/proc/loadavg", "").substr(0, 14).c_str());
}

Options parse_options(int argc, char** argv) {
    Options opt;
    for (int i = 1; i < argc; ++i) {
        const bool has_value = i + 1 < argc;
        if (std::strcmp(argv[i], "--repetitions") == 0 && has_value) {
            opt.repetitions = std::max(1, std::atoi(argv[++i]));
        } else if (std::strcmp(argv[i], "--plots") == 0 && has_value) {
            opt.plots = argv[++i];
        } else if (std::strcmp(argv[i], "--images") == 0 && has_value) {
            opt.images = argv[++i];
            std::filesystem::create_directories(*opt.images);
        } else if (std::strcmp(argv[i], "--max-width") == 0 && has_value) {
            opt.max_width = std::atoll(argv[++i]);
        } else {
            throw std::runtime_error(
                std::string("unknown argument ") + argv[i] +
                "; usage: bench_render [--repetitions N] [--plots DIR] [--images DIR] "
                "[--max-width N]");
        }
    }
    return opt;
}

}  // namespace

int main(int argc, char** argv) {
    try {
        const Options opt = parse_options(argc, argv);
        mallopt(M_MMAP_MAX, 0);
        mallopt(M_TRIM_THRESHOLD, INT_MAX);
        print_machine_note("machine at start");
        const std::string dir = FOVEA_DATASETS_DIR;
        std::vector<Row> rate_rows, width_rows, comparison_rows;
        // ch2 at rate 8 appears in two tables; measured once.
        std::map<std::pair<std::string, double>, Row> measured;
        auto row_of = [&](const DataSet& d, double rate) {
            const auto key = std::make_pair(d.name, rate);
            auto it = measured.find(key);
            if (it == measured.end()) it = measured.emplace(key, measure(d, rate, opt)).first;
            return it->second;
        };

        std::fprintf(stderr, "rate sweep\n");
        for (const auto& [name, source] : std::vector<std::pair<std::string, std::string>>{
                 {"shepp-logan-256", "phantom:shepp-logan:256"}, {"ch2", dir + "/ch2.nii.gz"}}) {
            const DataSet d = load_data_set(name, source);
            for (double rate : {1.0, 2.0, 4.0, 8.0, 16.0, 32.0})
                rate_rows.push_back(row_of(d, rate));
            if (name == "ch2") {
                for (double rate : {rate_infinity, 8.0}) comparison_rows.push_back(row_of(d, rate));
            }
        }
        {
            const DataSet d = load_data_set("brainsmall", dir + "/brainsmall.den");
            for (double rate : {rate_infinity, 8.0}) comparison_rows.push_back(row_of(d, rate));
        }

        std::fprintf(stderr, "width sweep\n");
        constexpr double width_rate = 8;
        for (std::int64_t n : {64, 128, 256, 512}) {
            if (n > opt.max_width) break;
            const DataSet d = load_data_set("shepp-logan-" + std::to_string(n),
                                            "phantom:shepp-logan:" + std::to_string(n));
            width_rows.push_back(row_of(d, width_rate));
        }

        print_rate_table(rate_rows);
        print_width_table(width_rows, width_rate);
        print_comparison_table(comparison_rows);
        print_goals(width_rows);
        std::printf("\n");
        print_machine_note("machine at end");
        if (opt.plots) write_plot_data(*opt.plots, rate_rows, width_rows);
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_render: %s\n", e.what());
        return 1;
    }
}
