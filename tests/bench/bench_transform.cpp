// Throughput of the S-transform (voxels/s) and of the foveal scheduler (nodes/s).
// Issue 2's goal: 512³ u8 forward in under 1 s on a 2-core machine.

#include <benchmark/benchmark.h>

#include "common/foveal/fovea.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/volume/phantom.hpp"
#include "common/wavelet/wavelet_volume.hpp"

namespace {

using namespace fovea::common;

const Volume& phantom(std::int64_t side, ScalarType type) {
    static std::map<std::pair<std::int64_t, ScalarType>, Volume> cache;
    auto it = cache.find({side, type});
    if (it != cache.end()) return it->second;
    Volume u8 = make_phantom({PhantomKind::shepp_logan, {side, side, side}});
    if (type == ScalarType::u16) {
        Volume v(u8.dims(), ScalarType::u16);
        auto src = u8.samples<std::uint8_t>();
        auto dst = v.samples<std::uint16_t>();
        for (std::size_t i = 0; i < src.size(); ++i)
            dst[i] = static_cast<std::uint16_t>(src[i] * 257);
        u8 = std::move(v);
    }
    return cache.emplace(std::pair{side, type}, std::move(u8)).first->second;
}

void BM_Forward(benchmark::State& state, ScalarType type) {
    const Volume& v = phantom(state.range(0), type);
    for (auto _ : state) {
        auto wv = WaveletVolume<std::int32_t>::forward(v);
        benchmark::DoNotOptimize(wv.approximation().data());
    }
    state.SetItemsProcessed(state.iterations() * v.voxel_count());
}

void BM_Inverse(benchmark::State& state, ScalarType type) {
    const Volume& v = phantom(state.range(0), type);
    const auto wv = WaveletVolume<std::int32_t>::forward(v);
    for (auto _ : state) {
        Volume back = wv.inverse();
        benchmark::DoNotOptimize(back.bytes().data());
    }
    state.SetItemsProcessed(state.iterations() * v.voxel_count());
}

void BM_SchedulerAllNodes(benchmark::State& state) {
    const std::int64_t side = state.range(0);
    const WaveletLayout layout({side, side, side},
                               WaveletLayout::default_levels({side, side, side}));
    const auto grid = volume_level_grid(layout);
    std::vector<ScheduledNode<3>> out;
    out.reserve(1 << 16);
    std::uint64_t nodes = 0;
    for (auto _ : state) {
        FovealScheduler<3> s(grid, fovea_from_voxel({side / 3, side / 2, side / 2}));
        while (true) {
            out.clear();
            if (s.next(out, 1 << 16) == 0) break;
            nodes += out.size();
        }
    }
    state.SetItemsProcessed(static_cast<std::int64_t>(nodes));
}

BENCHMARK_CAPTURE(BM_Forward, u8, ScalarType::u8)
    ->Arg(256)
    ->Arg(512)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Forward, u16, ScalarType::u16)
    ->Arg(256)
    ->Arg(512)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Inverse, u8, ScalarType::u8)
    ->Arg(256)
    ->Arg(512)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Inverse, u16, ScalarType::u16)
    ->Arg(256)
    ->Arg(512)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_SchedulerAllNodes)->Arg(256)->Arg(512)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
