// bench_bytes (issue 11, items 4 and 5): bytes on the wire. For each data set, the complete
// lossless stream in foveal order — the Opened approximation plus every NodeBatch payload —
// in the two encodings (per-batch zstd blocks, PROTOCOL.md §4.1, and the modelled encoding,
// §4.6), at a fast link's batch size (4096 nodes) and a slow one's (512), beside what a file
// would take: gzip −9 and zstd −19 of the raw samples. Then the picture a prefix gives: PSNR of
// the foveated volume in the 32³ and 64³ windows round the fovea and over the whole volume,
// against the bytes received, written as a table and as data files for scripts/plot-bytes.sh.
//
//   bench_bytes [--sets ch2,ch2bet,...] [--plots DIR] [--points N]
//
// Byte counts are exact and deterministic; the MB/s columns are medians of 3 on this machine.
#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "common/foveal/fovea.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/volume/volume_io.hpp"
#include "common/wavelet/wavelet_volume.hpp"
#include "proto/node_codec.hpp"
#include "proto/node_stream_codec.hpp"
#include "tests/bench/multiscale_pyramid.hpp"

namespace fs = std::filesystem;
using namespace fovea;
using Clock = std::chrono::steady_clock;

namespace {

struct DataSet {
    std::string name;
    std::string file;
    bool mri = true;  // the goal is stated for 8-bit MRI; label atlases are shown for contrast
};

struct Batch {
    std::vector<common::NodeKey> keys;
    std::vector<std::int32_t> coefficients;
};

std::vector<Batch> foveal_batches(const common::WaveletVolume<std::int32_t>& wv,
                                  const common::Position3& fovea, std::size_t size) {
    common::FovealScheduler<3> s(common::volume_level_grid(wv.layout()),
                                 common::fovea_from_voxel(fovea));
    std::vector<Batch> batches;
    std::vector<common::ScheduledNode<3>> out;
    while (s.next(out, size) > 0) {
        Batch b;
        for (const auto& n : out) {
            b.keys.push_back({n.level, n.position});
            const auto d = wv.node(b.keys.back());
            b.coefficients.insert(b.coefficients.end(), d.begin(), d.end());
        }
        batches.push_back(std::move(b));
        out.clear();
    }
    return batches;
}

std::size_t gzip9_size(std::span<const std::uint8_t> raw) {
    uLongf size = compressBound(raw.size());
    std::vector<Bytef> out(size);
    if (compress2(out.data(), &size, raw.data(), raw.size(), 9) != Z_OK) return 0;
    return size + 18 - 6;  // gzip's header and trailer instead of zlib's
}

std::size_t zstd19_size(std::span<const std::uint8_t> raw) {
    std::vector<std::uint8_t> out(ZSTD_compressBound(raw.size()));
    const std::size_t n = ZSTD_compress(out.data(), out.size(), raw.data(), raw.size(), 19);
    return ZSTD_isError(n) ? 0 : n;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

double seconds_since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

/// Squared-error sums over a box of the volume, as PSNR against the 8-bit peak.
struct Window {
    common::Position3 lo, hi;  // [lo, hi)
};

Window window_round(const common::Position3& fovea, std::int64_t side, const common::Dims3& d) {
    Window w;
    for (int a = 0; a < 3; ++a) {
        w.lo[a] = std::clamp<std::int64_t>(fovea[a] - side / 2, 0, std::max<std::int64_t>(0, d[a] - side));
        w.hi[a] = std::min<std::int64_t>(d[a], w.lo[a] + side);
    }
    return w;
}

double psnr(const common::Volume& got, const common::Volume& want, const Window& w) {
    const auto a = got.samples<std::uint8_t>();
    const auto b = want.samples<std::uint8_t>();
    const common::Dims3 d = want.dims();
    double sum = 0;
    std::size_t n = 0;
    for (std::int64_t z = w.lo[2]; z < w.hi[2]; ++z) {
        for (std::int64_t y = w.lo[1]; y < w.hi[1]; ++y) {
            const std::size_t row = static_cast<std::size_t>(d[0] * (y + d[1] * z));
            for (std::int64_t x = w.lo[0]; x < w.hi[0]; ++x) {
                const double e = double(a[row + x]) - double(b[row + x]);
                sum += e * e;
                ++n;
            }
        }
    }
    if (sum == 0) return std::numeric_limits<double>::infinity();
    return 10 * std::log10(255.0 * 255.0 / (sum / double(n)));
}

std::string db_text(double db) {
    if (std::isinf(db)) return "exact";
    char b[32];
    std::snprintf(b, sizeof b, "%.1f", db);
    return b;
}

struct StreamBytes {
    std::size_t zstd_blocks = 0, modelled = 0;
    double encode_mbs = 0, decode_mbs = 0;  // modelled, MB/s of coefficients (28 B a node)
};

StreamBytes measure_stream(const common::WaveletVolume<std::int32_t>& wv,
                           const std::vector<Batch>& batches) {
    StreamBytes r;
    std::size_t nodes = 0;
    for (const Batch& b : batches) {
        r.zstd_blocks += proto::encode_node_block<std::int32_t>(b.keys, b.coefficients).size();
        nodes += b.keys.size();
    }
    std::vector<double> enc, dec;
    for (int rep = 0; rep < 3; ++rep) {
        proto::NodeStreamEncoder encoder(wv.layout().levels());
        std::vector<std::vector<std::uint8_t>> payloads;
        payloads.reserve(batches.size());
        auto t = Clock::now();
        for (const Batch& b : batches) {
            payloads.push_back(encoder.encode<std::int32_t>(b.keys, b.coefficients));
        }
        enc.push_back(seconds_since(t));
        r.modelled = 0;
        for (const auto& p : payloads) r.modelled += p.size();
        proto::NodeStreamDecoder decoder;
        proto::NodeBlock<std::int32_t> block;
        t = Clock::now();
        for (std::size_t i = 0; i < batches.size(); ++i) {
            if (decoder.decode<std::int32_t>(payloads[i], batches[i].keys.size(), wv.layout(), 0,
                                             block) != proto::DecodeStatus::ok) {
                std::fprintf(stderr, "bench_bytes: batch %zu does not decode\n", i);
                std::exit(1);
            }
        }
        dec.push_back(seconds_since(t));
    }
    r.encode_mbs = 28.0 * double(nodes) / 1e6 / median(enc);
    r.decode_mbs = 28.0 * double(nodes) / 1e6 / median(dec);
    return r;
}

/// PSNR against bytes received for the modelled stream at 4096-node batches: the volume a
/// prefix gives (unsent details 0, the straightforward inverse), at about `points` byte counts
/// spaced evenly in log scale, and the bytes at which each window is first exact.
void psnr_curve(const DataSet& set, const common::Volume& original,
                const common::WaveletVolume<std::int32_t>& wv, const common::Position3& fovea,
                const std::vector<Batch>& batches, std::size_t approximation_bytes, int points,
                const fs::path& plots) {
    common::WaveletVolume<std::int32_t> held = wv;
    for (int l = 0; l < held.layout().levels(); ++l) {
        auto d = held.details(l);
        std::fill(d.begin(), d.end(), 0);
    }
    proto::NodeStreamEncoder encoder(wv.layout().levels());
    std::vector<std::size_t> sizes;
    std::size_t total = approximation_bytes;
    for (const Batch& b : batches) {
        sizes.push_back(encoder.encode<std::int32_t>(b.keys, b.coefficients).size());
        total += sizes.back();
    }
    const Window w32 = window_round(fovea, 32, original.dims());
    const Window w64 = window_round(fovea, 64, original.dims());
    const Window all{{0, 0, 0}, original.dims()};
    std::ofstream dat;
    if (!plots.empty()) {
        fs::create_directories(plots);
        dat.open(plots / ("psnr_" + set.name + ".dat"));
        dat << "# bytes psnr_32 psnr_64 psnr_whole (dB; 99 = exact)\n";
    }
    std::printf("\n#### %s: PSNR of the foveated volume against bytes received (modelled, 4096-node "
                "batches)\n\n| bytes | nodes | 32³ window dB | 64³ window dB | whole dB |\n"
                "|---|---|---|---|---|\n",
                set.name.c_str());
    const double first = double(approximation_bytes + sizes[0]);
    const double ratio = std::pow(double(total) / first, 1.0 / std::max(1, points - 1));
    double next = first;
    std::size_t bytes = approximation_bytes, nodes = 0;
    for (std::size_t i = 0; i < batches.size(); ++i) {
        for (std::size_t k = 0; k < batches[i].keys.size(); ++k) {
            const auto& key = batches[i].keys[k];
            auto d = held.details(key.level);
            const std::int64_t at = 7 * held.layout().node_index(key.level, key.position);
            std::copy_n(batches[i].coefficients.begin() + 7 * k, 7, d.begin() + at);
        }
        bytes += sizes[i];
        nodes += batches[i].keys.size();
        if (double(bytes) + 0.5 < next && i + 1 < batches.size()) continue;
        while (next <= double(bytes)) next *= ratio;
        const common::Volume v = held.inverse();
        const double p32 = psnr(v, original, w32), p64 = psnr(v, original, w64),
                     pall = psnr(v, original, all);
        std::printf("| %zu | %zu | %s | %s | %s |\n", bytes, nodes, db_text(p32).c_str(),
                    db_text(p64).c_str(), db_text(pall).c_str());
        auto finite = [](double db) { return std::isinf(db) ? 99.0 : db; };
        if (dat.is_open()) {
            dat << bytes << ' ' << finite(p32) << ' ' << finite(p64) << ' ' << finite(pall) << '\n';
        }
    }
}

/// The same curve for alternative (b), the multiscale pyramid (tests/bench/multiscale_pyramid.hpp:
/// 2× mean levels, 64³ chunks each zstd −19, coarsest level first, then nearest the fovea):
/// PSNR of the best volume the chunks so far paint, against their bytes.
void pyramid_curve(const DataSet& set, const common::Volume& original,
                   const common::Position3& fovea, int points, const fs::path& plots) {
    const bench::MultiscalePyramid pyramid(original, 64);
    const auto order = pyramid.fetch_order(
        {double(fovea[0]) + 0.5, double(fovea[1]) + 0.5, double(fovea[2]) + 0.5});
    std::vector<std::size_t> sizes;
    std::size_t total = 0;
    for (const auto& c : order) {
        const auto raw = pyramid.chunk_bytes(c);
        sizes.push_back(zstd19_size(std::span<const std::uint8_t>(
            reinterpret_cast<const std::uint8_t*>(raw.data()), raw.size())));
        total += sizes.back();
    }
    const Window w32 = window_round(fovea, 32, original.dims());
    const Window w64 = window_round(fovea, 64, original.dims());
    const Window all{{0, 0, 0}, original.dims()};
    std::ofstream dat;
    if (!plots.empty()) {
        dat.open(plots / ("pyramid_" + set.name + ".dat"));
        dat << "# bytes psnr_32 psnr_64 psnr_whole (dB; 99 = exact)\n";
    }
    std::printf("\n#### %s: the same for the multiscale pyramid (b) (%zu chunks, %.3f MB in all)\n\n"
                "| bytes | chunks | 32³ window dB | 64³ window dB | whole dB |\n|---|---|---|---|---|\n",
                set.name.c_str(), order.size(), total / 1e6);
    common::Volume best(original.dims(), original.type(), original.spacing());
    // The coarsest level is one chunk: it paints the whole grid, so the first picture is whole.
    const double first = double(sizes[0]);
    const double ratio = std::pow(double(total) / first, 1.0 / std::max(1, points - 1));
    double next = first;
    std::size_t bytes = 0;
    for (std::size_t i = 0; i < order.size(); ++i) {
        const auto raw = pyramid.chunk_bytes(order[i]);
        pyramid.paint(best, order[i], raw);
        bytes += sizes[i];
        if (double(bytes) + 0.5 < next && i + 1 < order.size()) continue;
        while (next <= double(bytes)) next *= ratio;
        const double p32 = psnr(best, original, w32), p64 = psnr(best, original, w64),
                     pall = psnr(best, original, all);
        std::printf("| %zu | %zu | %s | %s | %s |\n", bytes, i + 1, db_text(p32).c_str(),
                    db_text(p64).c_str(), db_text(pall).c_str());
        auto finite = [](double db) { return std::isinf(db) ? 99.0 : db; };
        if (dat.is_open()) {
            dat << bytes << ' ' << finite(p32) << ' ' << finite(p64) << ' ' << finite(pall) << '\n';
        }
    }
}

/// The lossy mode (PROTOCOL.md §4.6, encoding 3): for each step Δ, the complete quantized
/// stream's bytes against the lossless one, and the PSNR of what it reconstructs.
void quantized_rows(const DataSet& set, const common::Volume& original,
                    const common::WaveletVolume<std::int32_t>& wv, const common::Position3& fovea,
                    const std::vector<Batch>& batches, std::size_t approximation,
                    std::size_t lossless) {
    const Window w32 = window_round(fovea, 32, original.dims());
    const Window w64 = window_round(fovea, 64, original.dims());
    const Window all{{0, 0, 0}, original.dims()};
    for (double step : {2.0, 4.0, 6.0, 8.0, 12.0, 16.0}) {
        proto::NodeStreamEncoder encoder(wv.layout().levels());
        proto::NodeStreamDecoder decoder;
        common::WaveletVolume<std::int32_t> held = wv;
        std::size_t bytes = approximation;
        proto::NodeBlock<std::int32_t> block;
        for (const Batch& b : batches) {
            const auto payload = encoder.encode<std::int32_t>(b.keys, b.coefficients, step);
            bytes += payload.size();
            if (decoder.decode<std::int32_t>(payload, b.keys.size(), wv.layout(), step, block) !=
                proto::DecodeStatus::ok) {
                std::fprintf(stderr, "bench_bytes: a quantized batch does not decode\n");
                std::exit(1);
            }
            for (std::size_t k = 0; k < block.keys.size(); ++k) {
                const auto& key = block.keys[k];
                const std::int64_t at = 7 * held.layout().node_index(key.level, key.position);
                std::copy_n(block.coefficients.begin() + 7 * k, 7,
                            held.details(key.level).begin() + at);
            }
        }
        const common::Volume v = held.inverse();
        std::printf("| %s | %.0f | %.3f | %.2f | %s | %s | %s |\n", set.name.c_str(), step,
                    bytes / 1e6, double(bytes) / double(lossless),
                    db_text(psnr(v, original, w32)).c_str(),
                    db_text(psnr(v, original, w64)).c_str(),
                    db_text(psnr(v, original, all)).c_str());
        std::fflush(stdout);
    }
}

}  // namespace

int main(int argc, char** argv) {
    const std::string dir = FOVEA_DATASETS_DIR;
    std::vector<DataSet> sets = {{"ch2", dir + "/ch2.nii.gz"},
                                 {"ch2bet", dir + "/ch2bet.nii.gz"},
                                 {"ch2better", dir + "/ch2better.nii.gz"},
                                 {"brainsmall", dir + "/brainsmall.den"},
                                 {"aal", dir + "/aal.nii.gz", false},
                                 {"brodmann", dir + "/brodmann.nii.gz", false}};
    std::vector<std::string> chosen;
    fs::path plots;
    int points = 14;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string flag = argv[i];
        const std::string value = argv[i + 1];
        if (flag == "--sets") {
            for (std::size_t a = 0, b; a <= value.size(); a = b + 1) {
                b = value.find(',', a);
                if (b == std::string::npos) b = value.size();
                chosen.push_back(value.substr(a, b - a));
            }
        } else if (flag == "--plots") {
            plots = value;
        } else if (flag == "--points") {
            points = std::stoi(value);
        } else {
            std::fprintf(stderr, "bench_bytes: unknown option %s\n", flag.c_str());
            return 2;
        }
    }
    if (!chosen.empty()) {
        std::erase_if(sets, [&](const DataSet& s) {
            return std::find(chosen.begin(), chosen.end(), s.name) == chosen.end();
        });
    }

    std::printf("## The complete lossless stream against the raw volume compressed (MB = 10^6 B)\n\n");
    std::printf("| data set | voxels | gzip −9 | zstd −19 | batch | zstd blocks (§4.1) | modelled "
                "(§4.6) | modelled / zstd −19 | encode MB/s | decode MB/s |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
    struct Lossy {
        DataSet set;
        common::Volume volume;
        std::vector<Batch> batches;
        std::size_t approximation = 0, lossless = 0;
    };
    std::vector<Lossy> lossy;
    for (const DataSet& set : sets) {
        if (!fs::exists(set.file)) {
            std::fprintf(stderr, "bench_bytes: %s is missing (scripts/fetch-datasets.sh)\n",
                         set.file.c_str());
            continue;
        }
        const common::Volume v = common::load_volume(set.file);
        const auto raw = std::span<const std::uint8_t>(
            reinterpret_cast<const std::uint8_t*>(v.bytes().data()), v.bytes().size());
        const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
        const common::Position3 fovea{v.dims()[0] / 2, v.dims()[1] / 2, v.dims()[2] / 2};
        const std::size_t approximation =
            proto::encode_coefficients<std::int32_t>(wv.approximation()).size();
        const std::size_t gz = gzip9_size(raw), z19 = zstd19_size(raw);
        std::vector<Batch> batches4096;
        for (std::size_t size : {4096u, 512u}) {
            auto batches = foveal_batches(wv, fovea, size);
            const StreamBytes s = measure_stream(wv, batches);
            const double modelled = double(s.modelled + approximation);
            std::printf("| %s%s | %lld | %.3f | %.3f | %zu | %.3f | %.3f | %.3f | %.0f | %.0f |\n",
                        set.name.c_str(), set.mri ? "" : " (labels)",
                        static_cast<long long>(v.voxel_count()), gz / 1e6, z19 / 1e6, size,
                        (s.zstd_blocks + approximation) / 1e6, modelled / 1e6,
                        modelled / double(z19), s.encode_mbs, s.decode_mbs);
            std::fflush(stdout);
            if (size == 4096) batches4096 = std::move(batches);
        }
        if (set.mri && v.type() == common::ScalarType::u8) {
            psnr_curve(set, v, wv, fovea, batches4096, approximation, points, plots);
            pyramid_curve(set, v, fovea, points, plots);
            std::size_t lossless = approximation;
            proto::NodeStreamEncoder encoder(wv.layout().levels());
            for (const Batch& b : batches4096) {
                lossless += encoder.encode<std::int32_t>(b.keys, b.coefficients).size();
            }
            lossy.push_back({set, v, std::move(batches4096), approximation, lossless});
        }
    }
    std::printf("\n## The lossy mode: complete quantized streams (modelled, 4096-node batches)\n\n"
                "| data set | finest step Δ | MB | of lossless | 32³ window dB | 64³ window dB | "
                "whole dB |\n|---|---|---|---|---|---|---|\n");
    for (const auto& l : lossy) {
        const auto wv = common::WaveletVolume<std::int32_t>::forward(l.volume);
        const common::Dims3 d = l.volume.dims();
        quantized_rows(l.set, l.volume, wv, {d[0] / 2, d[1] / 2, d[2] / 2}, l.batches,
                       l.approximation, l.lossless);
    }
    return 0;
}
