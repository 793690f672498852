// Oblique render figures (issue 9; thesis Fig. 2.10 b): frame time against the viewing angle,
// 0–90° in azimuth (el 0) and in elevation (az 0), for the default renderer (thick rays on
// index-axis views, the adaptive lattice of exact rays elsewhere), the exact per-pixel leaf
// caster and VolPack at the same angle, with the adaptive picture's PSNR against the exact
// one (whole image and the 64×64 window round the fovea, 8-bit) and its work counts. Printed
// as a Markdown table; medians of repetitions; run on demand, never as a test.
//
//   bench_oblique [--size N] [--rate R] [--repetitions N] [--data SPEC] [--images DIR]
//                 [--views "az=30,el=0;az=0,el=45"] [--tolerance T] [--plots DIR]
//
// --plots DIR writes DIR/render_vs_angle.dat for scripts/plot-bench.sh.
//
// SPEC is a volume file or a phantom spec (default phantom:shepp-logan:512). VolPack renders
// the held volume voxel for voxel (rasterised), classified once; its preprocessing is not in
// its frame time. Both fovea renderers use both cores; VolPack is single-threaded.

#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "client/io/image_io.hpp"
#include "client/render/render_view.hpp"
#include "common/foveal/fovea.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/volume/volume_io.hpp"
#include "common/wavelet/wavelet_volume.hpp"
#include "tests/bench/volpack_renderer.hpp"

namespace {

using namespace fovea;
using Clock = std::chrono::steady_clock;
using C = std::int32_t;

double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t h = v.size() / 2;
    return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
}

double psnr(const client::Image& a, const client::Image& b, int x0, int y0, int x1, int y1) {
    const auto qa = client::to_rgb8(a), qb = client::to_rgb8(b);
    double sum = 0;
    std::size_t n = 0;
    for (int y = std::max(0, y0); y < std::min(a.height, y1); ++y)
        for (int x = std::max(0, x0); x < std::min(a.width, x1); ++x)
            for (int c = 0; c < 3; ++c) {
                const std::size_t i = 3 * (static_cast<std::size_t>(y) * a.width + x) + c;
                sum += (double(qa[i]) - qb[i]) * (double(qa[i]) - qb[i]);
                ++n;
            }
    return sum == 0 ? INFINITY : 10 * std::log10(255.0 * 255.0 * double(n) / sum);
}

}  // namespace

int main(int argc, char** argv) {
    int size = 512, repetitions = 5;
    double rate = 8;
    std::string data = "phantom:shepp-logan:512";
    std::optional<std::filesystem::path> images, plots;
    double tolerance = -1;   // < 0: the renderer's default
    std::string only_views;  // views separated by ';'
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string key = argv[i], value = argv[i + 1];
        if (key == "--size")
            size = std::stoi(value);
        else if (key == "--rate")
            rate = std::stod(value);
        else if (key == "--repetitions")
            repetitions = std::stoi(value);
        else if (key == "--data")
            data = value;
        else if (key == "--images")
            images = value;
        else if (key == "--views")
            only_views = value;
        else if (key == "--tolerance")
            tolerance = std::stod(value);
        else if (key == "--plots")
            plots = value;
        else {
            std::fprintf(stderr, "bench_oblique: unknown option %s\n", key.c_str());
            return 2;
        }
    }
    // Keep freed memory for reuse, as bench_render does: frames are timed warm.
    if (images) std::filesystem::create_directories(*images);
    std::FILE* dat = nullptr;
    if (plots) {
        std::filesystem::create_directories(*plots);
        dat = std::fopen((*plots / "render_vs_angle.dat").string().c_str(), "w");
        if (!dat) {
            std::fprintf(stderr, "bench_oblique: cannot write %s\n", plots->c_str());
            return 1;
        }
        std::fprintf(dat, "# sweep angle_deg default_ms exact_ms volpack_ms axis_ms\n");
    }

    std::fprintf(stderr, "loading %s ...\n", data.c_str());
    const common::Volume volume = common::load_volume(data);
    const auto wv = common::WaveletVolume<C>::forward(volume);
    const auto& n = volume.dims();
    const common::Position3 fovea{n[0] / 2 + n[0] / 8, n[1] / 2, n[2] / 2 - n[2] / 16};
    const auto gamma = common::fovea_from_voxel(fovea);
    const auto [lo, hi] = volume.value_range();
    const double unit = std::min({volume.spacing()[0], volume.spacing()[1], volume.spacing()[2]});
    const client::BakedTransferFunction tf(
        client::TransferFunction::preset("mri-brain", lo, hi, unit), lo, hi, true);

    std::vector<C> approximation(wv.approximation().begin(), wv.approximation().end());
    client::SuperVoxelOctree<C> octree(wv.header(), approximation);
    common::NodeSet<C> nodes;
    common::FovealScheduler<3> scheduler(common::volume_level_grid(wv.layout()), gamma, rate);
    std::vector<common::ScheduledNode<3>> order;
    while (scheduler.next(order, 1 << 16) > 0) {
    }
    for (const auto& o : order) {
        const auto d = wv.node({o.level, o.position});
        octree.apply({o.level, o.position}, d);
        nodes.insert({o.level, o.position}, d);
    }
    std::fprintf(stderr, "held %zu nodes; VolPack classify ...\n", octree.node_count());
    const common::Volume held = octree.rasterize();

    client::RenderSettings settings;
    settings.size = size;
    if (tolerance >= 0) settings.oblique_tolerance = tolerance;
    // What the client's frame loop keeps between frames (the Player's), so the warm loops
    // below time what a client's frames cost.
    client::FrameBuffers buffers;
    const auto render = [&](client::RendererKind kind, client::RenderStats* stats) {
        return client::render_view<C>(wv.header(), approximation, nodes, octree, tf, settings, kind,
                                      gamma, stats, &buffers);
    };
    const auto time_frames = [&](client::RendererKind kind, int reps) {
        buffers.spare = render(kind, nullptr);  // warm
        std::vector<double> t;
        for (int i = 0; i < reps; ++i) {
            const auto t0 = Clock::now();
            buffers.spare = render(kind, nullptr);
            t.push_back(ms_since(t0));
        }
        return median(t);
    };

    // The user's number first: the process's first frames, cold (fresh buffers, page faults),
    // before the allocator is told to keep freed memory for the warm loops below.
    settings.view = client::parse_world_view("az=30,el=20");
    auto t_cold = Clock::now();
    render(client::RendererKind::thick, nullptr);
    const double cold_oblique_ms = ms_since(t_cold);
    settings.view = client::parse_world_view("left");
    t_cold = Clock::now();
    render(client::RendererKind::thick, nullptr);
    const double cold_axis_ms = ms_since(t_cold);
    mallopt(M_MMAP_THRESHOLD, INT_MAX);
    mallopt(M_TRIM_THRESHOLD, INT_MAX);
    settings.view = client::parse_world_view("left");
    const double axis_ms = time_frames(client::RendererKind::thick, 3 * repetitions);
    // The same view through the column renderer's own entry point, without the world camera:
    // what placing the columns on the world image costs.
    double columns_ms = 0;
    {
        client::RenderSettings s = settings;
        s.index_view = client::ViewAxis::pos_x;
        std::vector<double> t;
        client::render_thick_rays(octree, tf, s, gamma);
        for (int i = 0; i < 3 * repetitions; ++i) {
            const auto t0 = Clock::now();
            client::render_thick_rays(octree, tf, s, gamma);
            t.push_back(ms_since(t0));
        }
        columns_ms = median(t);
    }
    const client::Camera axis_camera = client::make_camera(wv.header(), settings);
    fovea::bench::VolpackRenderer vp(held, tf, axis_camera.width(), axis_camera.height());
    const double classify_ms = vp.classify();

    std::printf(
        "\n## Render time against the viewing angle (%s, %lld×%lld×%lld, r0 = %g, %d px, "
        "median ms; thesis Fig. 2.10 b)\n\n",
        data.c_str(), (long long)n[0], (long long)n[1], (long long)n[2], rate, size);
    std::printf(
        "Axis view (left, thick rays): %.2f ms through render_view (%.2f ms for "
        "render_thick_rays alone, the index-axis image). VolPack classify: %.0f ms.\n",
        axis_ms, columns_ms, classify_ms);
    std::printf(
        "First frames of the process, cold: oblique (az=30,el=20) %.2f ms, axis (left) "
        "%.2f ms.\n\n",
        cold_oblique_ms, cold_axis_ms);
    std::printf(
        "| view | default ms | exact ms | VolPack ms | VolPack / default | default / axis "
        "| rays | visits | splits | warp px | PSNR image dB | PSNR fovea dB |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    std::vector<std::string> views;
    for (int a = 0; a <= 90; a += 15) views.push_back("az=" + std::to_string(a) + ",el=0");
    for (int e = 15; e <= 90; e += 15) views.push_back("az=0,el=" + std::to_string(e));
    if (!only_views.empty()) {
        views.clear();
        std::size_t start = 0;
        while (start <= only_views.size()) {
            const std::size_t semi = only_views.find(';', start);
            views.push_back(
                only_views.substr(start, semi == std::string::npos ? semi : semi - start));
            start = semi == std::string::npos ? only_views.size() + 1 : semi + 1;
        }
    }
    bool in_elevation = false;
    std::string first_row;
    for (const auto& view : views) {
        std::fprintf(stderr, "  %s ...\n", view.c_str());
        settings.view = client::parse_world_view(view);
        client::RenderStats stats;
        const client::Image fast = render(client::RendererKind::thick, &stats);
        const double fast_ms = time_frames(client::RendererKind::thick, repetitions);
        const client::Image exact = render(client::RendererKind::exact, nullptr);
        const double exact_ms = time_frames(client::RendererKind::exact, 1);
        const client::Camera camera = client::make_camera(wv.header(), settings);
        vp.set_view(settings.view.direction, settings.view.up, camera.width(), camera.height());
        vp.render();
        std::vector<double> vt;
        for (int i = 0; i < repetitions; ++i) vt.push_back(vp.render());
        const double vp_ms = median(vt);
        const common::Vec3 f = camera.project({gamma[0], gamma[1], gamma[2]});
        const int fx = int(std::floor(f[0])), fy = int(std::floor(f[1]));
        std::printf(
            "| %s | %.2f | %.0f | %.0f | %.1f× | %.2f× | %llu | %llu | %llu | %llu | %.1f "
            "| %.1f |\n",
            view.c_str(), fast_ms, exact_ms, vp_ms, vp_ms / fast_ms, fast_ms / axis_ms,
            (unsigned long long)stats.rays, (unsigned long long)stats.visits,
            (unsigned long long)stats.splits, (unsigned long long)stats.warp_pixels,
            psnr(fast, exact, 0, 0, fast.width, fast.height),
            psnr(fast, exact, fx - 32, fy - 32, fx + 32, fy + 32));
        std::fflush(stdout);
        if (dat) {
            // Two sweeps (azimuth with el 0, then elevation) as two gnuplot data blocks.
            const bool elevation = view.rfind("az=0,el=", 0) == 0 && view != "az=0,el=0";
            if (elevation && !in_elevation) {
                // The elevation sweep starts where the azimuth one did, at (0, 0).
                std::fprintf(dat, "\n\n%s", first_row.c_str());
                in_elevation = true;
            }
            char row[160];
            std::snprintf(row, sizeof row, "%s %g %.3f %.3f %.3f %.3f\n", elevation ? "el" : "az",
                          elevation ? settings.view.el_deg : settings.view.az_deg, fast_ms,
                          exact_ms, vp_ms, axis_ms);
            std::fputs(row, dat);
            if (first_row.empty()) {
                first_row = row;
                first_row.replace(0, 2, "el");
            }
        }
        if (images) {
            std::string name = view;
            std::replace(name.begin(), name.end(), ',', '_');
            std::replace(name.begin(), name.end(), '=', '-');
            client::write_image(fast, *images / (name + "_default.png"));
            client::write_image(exact, *images / (name + "_exact.png"));
            client::write_image(vp.image(), *images / (name + "_volpack.png"));
        }
    }
    if (dat) std::fclose(dat);
    return 0;
}
