#include "common/tool/tool_commands.hpp"

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <optional>

#include "common/foveal/fovea.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/util/command_line.hpp"
#include "common/util/errors.hpp"
#include "common/volume/phantom.hpp"
#include "common/volume/volume_io.hpp"
#include "common/wavelet/super_voxel_leaves.hpp"
#include "common/wavelet/wavelet_volume.hpp"

namespace fovea::tool {
namespace {

using namespace fovea::common;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string dims_text(const Dims3& d) {
    return std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " + std::to_string(d[2]);
}

int levels_for(const Volume& v, int requested) {
    return requested < 0 ? WaveletLayout::default_levels(v.dims()) : requested;
}

void print_info(const Volume& v, int requested_levels, std::ostream& out) {
    const auto [lo, hi] = v.value_range();
    const int levels = levels_for(v, requested_levels);
    const WaveletLayout layout(v.dims(), levels);
    std::uint64_t nodes = volume_level_grid(layout).total_nodes();
    out << "source: " << v.source() << "\n"
        << "dims: " << dims_text(v.dims()) << "\n"
        << "type: " << to_string(v.type()) << "\n"
        << "spacing_mm: " << v.spacing()[0] << " " << v.spacing()[1] << " " << v.spacing()[2]
        << "\n"
        << "range: " << lo << " " << hi << "\n"
        << "affine:";
    for (int r = 0; r < 3; ++r) {
        out << (r ? " |" : "");
        for (int c = 0; c < 4; ++c) out << " " << v.affine().m[r * 4 + c];
    }
    out << "\n"
        << "levels: " << levels
        << (requested_levels < 0 ? " (default: smallest L with ceil(max dim / 2^L) <= 16)"
                                 : " (--levels)")
        << "\n"
        << "padded: " << dims_text(layout.padded()) << "\n"
        << "approximation: " << dims_text(layout.approximation_dims()) << "\n"
        << "nodes: " << nodes << "\n";
}

int run_transform(const Volume& v, int requested_levels, int threads, std::ostream& out,
                  std::ostream& err) {
    const int levels = levels_for(v, requested_levels);
    const auto t0 = Clock::now();
    const AnyWaveletVolume wv = forward_transform(v, levels, threads);
    const double forward_s = seconds_since(t0);
    const auto t1 = Clock::now();
    const Volume back = std::visit([&](const auto& w) { return w.inverse(threads); }, wv);
    const double inverse_s = seconds_since(t1);

    double worst = 0;
    visit_samples(v, [&](const auto& a) {
        using T = typename std::decay_t<decltype(a)>::value_type;
        const auto b = back.samples<T>();
        for (std::size_t i = 0; i < a.size(); ++i)
            worst = std::max(worst, std::abs(double(a[i]) - double(b[i])));
    });
    const auto [lo, hi] = v.value_range();
    const bool lossless = worst == 0;
    const bool ok = is_integer(v.type()) ? lossless : worst <= 1e-6 * std::max(hi - lo, 1e-30);
    const double mvox = double(v.voxel_count()) / 1e6;
    out << std::fixed << std::setprecision(3) << "levels: " << levels << "\n"
        << "forward_s: " << forward_s << " (" << std::setprecision(1) << mvox / forward_s
        << " Mvoxel/s)\n"
        << std::setprecision(3) << "inverse_s: " << inverse_s << " (" << std::setprecision(1)
        << mvox / inverse_s << " Mvoxel/s)\n"
        << std::setprecision(9) << "max_abs_error: " << worst << "\n"
        << "round_trip: "
        << (lossless ? "lossless"
            : ok     ? "within 1e-6 of the range"
                     : "FAILED")
        << "\n";
    if (!ok) err << "fovea-tool: round trip of " << v.source() << " is not exact\n";
    return ok ? 0 : 1;
}

struct SliceRequest {
    int axis = 2;
    std::int64_t index = 0;
};

SliceRequest parse_slice(const std::string& text) {
    const auto eq = text.find('=');
    if (eq != 1 || (text[0] != 'x' && text[0] != 'y' && text[0] != 'z')) {
        throw UsageError("--slice '" + text + "': expected AXIS=K with AXIS x, y or z");
    }
    SliceRequest s{text[0] - 'x', 0};
    try {
        std::size_t used = 0;
        s.index = std::stoll(text.substr(2), &used);
        if (used != text.size() - 2) throw std::invalid_argument("trailing");
    } catch (const std::exception&) {
        throw UsageError("--slice '" + text + "': K must be an integer");
    }
    return s;
}

template <Coefficient C>
Volume foveate(const WaveletVolume<C>& wv, const FoveaPoint<3>& fovea, double rate,
               std::ostream& out) {
    FovealScheduler<3> scheduler(volume_level_grid(wv.layout()), fovea, rate);
    std::vector<ScheduledNode<3>> order;
    while (scheduler.next(order, 1 << 16) > 0) {
    }
    NodeSet<C> held;
    held.reserve(order.size());
    for (const auto& n : order) held.insert({n.level, n.position}, wv.node({n.level, n.position}));
    const auto octree = SuperVoxelLeaves<C>::build(wv.header(), wv.approximation(), held);
    out << "nodes: " << held.size() << " of " << scheduler.total_count() << "\n"
        << "super_voxels: " << octree.leaves().size() << "\n"
        << "coefficients: " << wv.approximation().size() + 7 * held.size() << " ("
        << std::setprecision(3) << std::fixed
        << 100.0 * double(wv.approximation().size() + 7 * held.size()) /
               double(voxel_count(wv.layout().dims()))
        << "% of the voxels)\n";
    return octree.rasterize();
}

/// The volume `file` names; `phantom_type` ("" for the default) applies to phantoms only.
Volume load(const std::string& file, const std::string& phantom_type) {
    if (phantom_type.empty()) return load_volume(file);
    const auto type = parse_scalar_type(phantom_type);
    if (!type) throw UsageError("--type '" + phantom_type + "': expected u8, u16, i16 or f32");
    if (!is_phantom_spec(file)) {
        throw UsageError("--type applies to phantoms; " + file + " has its own sample type");
    }
    return make_phantom(parse_phantom_spec(file), *type);
}

}  // namespace

int run(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
    CLI::App app{"fovea-tool: inspect, transform and foveate a volume"};
    app.require_subcommand(1);
    std::string file, phantom_type;
    int levels = -1;
    int threads = 0;
    auto add_common = [&](CLI::App* cmd) {
        cmd->add_option("file", file,
                        "volume file, image-stack or DICOM-series folder, or phantom:NAME:SIZE")
            ->required();
        cmd->add_option("--levels", levels,
                        "wavelet levels L (default: smallest L with ceil(max dim / 2^L) <= 16)")
            ->check(CLI::Range(0, max_levels));
        cmd->add_option("--type", phantom_type,
                        "sample type of a phantom: u8 (default), u16, i16 or f32");
    };
    CLI::App* info = app.add_subcommand("info", "dims, type, spacing, range and levels");
    add_common(info);
    CLI::App* transform = app.add_subcommand("transform", "round-trip check and timing");
    add_common(transform);
    transform->add_option("--threads", threads, "threads (default: all cores)")
        ->check(CLI::Range(0, 1024));
    CLI::App* convert = app.add_subcommand(
        "convert", "write the volume (e.g. a phantom, with --type) to a volume file");
    add_common(convert);
    std::string convert_out;
    convert->add_option("--out", convert_out, "output: .nrrd/.nhdr/.nii/.nii.gz")->required();
    CLI::App* foveate_cmd = app.add_subcommand("foveate", "the rate-r foveated volume or a slice");
    add_common(foveate_cmd);
    std::string fovea_voxel, fovea_mm, slice, out_path;
    double rate = 0;
    auto* fv = foveate_cmd->add_option("--fovea", fovea_voxel, "fovea voxel i,j,k");
    auto* fm = foveate_cmd->add_option("--fovea-mm", fovea_mm, "fovea in world mm x,y,z");
    fv->excludes(fm);
    foveate_cmd->add_option("--rate", rate, "foveal rate r > 0 (inf: everything)")->required();
    foveate_cmd->add_option("--slice", slice, "write slice AXIS=K as an image instead");
    foveate_cmd
        ->add_option("--out", out_path,
                     "output: .nrrd/.nhdr/.nii/.nii.gz, or an image "
                     "with --slice")
        ->required();

    if (const auto code = common::cli::parse(app, "fovea-tool", argc, argv, out, err)) return *code;

    try {
        if (foveate_cmd->parsed() && fovea_voxel.empty() && fovea_mm.empty()) {
            throw UsageError("foveate needs --fovea i,j,k or --fovea-mm x,y,z");
        }
        if (foveate_cmd->parsed() && !(rate > 0)) throw UsageError("--rate must be > 0");
        const Volume volume = load(file, phantom_type);
        if (info->parsed()) {
            print_info(volume, levels, out);
            return 0;
        }
        if (transform->parsed()) return run_transform(volume, levels, threads, out, err);
        if (convert->parsed()) {
            write_volume(volume, convert_out);
            out << "wrote: " << convert_out << "\n";
            return 0;
        }

        const Position3 voxel =
            fovea_voxel.empty()
                ? voxel_from_world(parse_vec3(fovea_mm, "--fovea-mm"), volume.affine(),
                                   volume.dims(), "--fovea-mm")
                : checked_voxel(parse_voxel(fovea_voxel, "--fovea"), volume.dims(), "--fovea");
        std::optional<SliceRequest> slice_request;
        if (!slice.empty()) {
            slice_request = parse_slice(slice);
            const std::int64_t n = volume.dims()[slice_request->axis];
            if (slice_request->index < 0 || slice_request->index >= n) {
                throw UsageError("--slice " + slice + " is outside [0, " + std::to_string(n - 1) +
                                 "]");
            }
        }
        out << "fovea_voxel: " << voxel[0] << "," << voxel[1] << "," << voxel[2] << "\n";
        const AnyWaveletVolume wv = forward_transform(volume, levels_for(volume, levels));
        const Volume foveated = std::visit(
            [&](const auto& w) { return foveate(w, fovea_from_voxel(voxel), rate, out); }, wv);
        if (slice_request) {
            const auto [lo, hi] = volume.value_range();
            write_slice_image(foveated, slice_request->axis, slice_request->index, out_path, lo,
                              hi);
        } else {
            write_volume(foveated, out_path);
        }
        out << "wrote: " << out_path << "\n";
        return 0;
    } catch (const UsageError& e) {
        err << "fovea-tool: " << e.what() << "\n";
        return 2;
    } catch (const std::exception& e) {
        err << "fovea-tool: " << e.what() << "\n";
        return 1;
    }
}

}  // namespace fovea::tool
