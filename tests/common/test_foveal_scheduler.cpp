// The foveal order (DESIGN.md §3) against a brute-force reference: every node enumerated,
// ρ_eff computed directly, sorted by (ρ_eff, level, z, y, x).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "common/foveal/fovea.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/util/errors.hpp"

namespace fovea::common {
namespace {

template <std::size_t D>
std::vector<ScheduledNode<D>> all_nodes(const LevelGrid<D>& grid, const FoveaPoint<D>& fovea) {
    std::vector<ScheduledNode<D>> nodes;
    for (int l = 0; l < grid.levels(); ++l) {
        const auto& n = grid.counts[l];
        std::array<std::int64_t, D> p{};
        std::uint64_t count = 1;
        for (auto v : n) count *= v;
        for (std::uint64_t i = 0; i < count; ++i) {
            std::uint64_t r = i;
            for (std::size_t a = 0; a < D; ++a) {
                p[a] = r % n[a];
                r /= n[a];
            }
            nodes.push_back({l, p, effective_foveal_distance(grid, l, p, fovea)});
        }
    }
    return nodes;
}

template <std::size_t D>
std::vector<ScheduledNode<D>> brute_force_order(const LevelGrid<D>& grid,
                                                const FoveaPoint<D>& fovea, double stop_rate) {
    auto nodes = all_nodes(grid, fovea);
    std::erase_if(nodes, [&](const auto& n) { return !(n.rho_eff < stop_rate); });
    std::sort(nodes.begin(), nodes.end(), [](const auto& a, const auto& b) {
        if (a.rho_eff != b.rho_eff) return a.rho_eff < b.rho_eff;
        if (a.level != b.level) return a.level < b.level;
        for (int i = int(D) - 1; i >= 0; --i)
            if (a.position[i] != b.position[i]) return a.position[i] < b.position[i];
        return false;
    });
    return nodes;
}

template <std::size_t D>
std::vector<ScheduledNode<D>> drain(FovealScheduler<D>& s, std::size_t batch = 97) {
    std::vector<ScheduledNode<D>> out;
    while (s.next(out, batch) > 0) {
    }
    return out;
}

LevelGrid<3> volume_grid(const Dims3& dims, int levels) {
    return volume_level_grid(WaveletLayout(dims, levels));
}

LevelGrid<2> tile_grid(int zooms) {
    LevelGrid<2> g;
    for (int z = 0; z < zooms; ++z) {
        g.counts.push_back({std::int64_t{1} << z, std::int64_t{1} << z});
        g.block_side.push_back(double(std::int64_t{1} << (zooms - 1 - z)));
    }
    return g;
}

TEST(FovealScheduler, YieldsExactlyTheBruteForceOrderIn3D) {
    for (const auto& [dims, levels] : std::vector<std::pair<Dims3, int>>{
             {{37, 29, 21}, 3}, {{64, 64, 64}, 4}, {{9, 6, 5}, 2}, {{96, 80, 72}, 4}}) {
        const auto grid = volume_grid(dims, levels);
        for (const Position3 v : {Position3{0, 0, 0}, Position3{dims[0] / 2, dims[1] / 3, 1},
                                  Position3{dims[0] - 1, dims[1] - 1, dims[2] - 1}}) {
            const auto fovea = fovea_from_voxel(v);
            FovealScheduler<3> s(grid, fovea);
            EXPECT_EQ(drain(s), brute_force_order(grid, fovea, INFINITY))
                << dims[0] << "x" << dims[1] << "x" << dims[2] << " L=" << levels;
            EXPECT_TRUE(s.done());
            EXPECT_EQ(s.sent_count(), grid.total_nodes());
        }
    }
}

TEST(FovealScheduler, YieldsExactlyTheBruteForceOrderIn2DForMapTiles) {
    const auto grid = tile_grid(8);
    for (const FoveaPoint<2> fovea : {FoveaPoint<2>{10.3, 77.9}, FoveaPoint<2>{0, 0},
                                      FoveaPoint<2>{64, 64}, FoveaPoint<2>{127.99, 3.5}}) {
        FovealScheduler<2> s(grid, fovea);
        EXPECT_EQ(drain(s), brute_force_order(grid, fovea, INFINITY));
    }
}

TEST(FovealScheduler, ShellsAreDisjointAndTheirUnionIsEveryNode) {
    const auto grid = volume_grid({50, 41, 33}, 3);
    FovealScheduler<3> s(grid, fovea_from_voxel({20, 5, 30}));
    std::set<std::tuple<int, std::int64_t, std::int64_t, std::int64_t>> seen;
    int previous_shell = 0;
    std::vector<ScheduledNode<3>> batch;
    while (!s.done()) {
        batch.clear();
        const int shell = s.current_shell();
        s.next(batch, 1);
        ASSERT_EQ(batch.size(), 1u);
        const auto& n = batch[0];
        // Shell k holds k−1 <= ρ_eff < k, and shells come in order.
        EXPECT_LE(shell - 1, n.rho_eff);
        EXPECT_LT(n.rho_eff, shell);
        EXPECT_GE(shell, previous_shell);
        previous_shell = shell;
        EXPECT_TRUE(seen.insert({n.level, n.position[0], n.position[1], n.position[2]}).second);
    }
    EXPECT_EQ(seen.size(), grid.total_nodes());
}

TEST(FovealScheduler, RateRSetHoldsItsAncestorsForRAtLeastOne) {
    const auto grid = volume_grid({100, 70, 45}, 4);
    for (const Position3 v :
         {Position3{0, 0, 0}, Position3{50, 35, 22}, Position3{99, 1, 44}, Position3{31, 32, 33}}) {
        const auto fovea = fovea_from_voxel(v);
        for (double r : {1.0, 1.5, 2.0, 3.0, 7.25}) {
            for (const auto& n : all_nodes(grid, fovea)) {
                const double rho = foveal_distance(grid, n.level, n.position, fovea);
                if (!(rho < r) || n.level == 0) continue;
                auto parent = n.position;
                for (auto& c : parent) c /= 2;
                EXPECT_LT(foveal_distance(grid, n.level - 1, parent, fovea), r);
                // Hence ρ_eff = ρ inside the set.
                EXPECT_LT(n.rho_eff, r);
            }
        }
    }
}

TEST(FovealScheduler, StopRateYieldsExactlyTheRateRSet) {
    const auto grid = volume_grid({64, 48, 40}, 4);
    const auto fovea = fovea_from_voxel({10, 40, 20});
    for (double r : {0.5, 1.0, 2.0, 2.5, 4.0}) {
        FovealScheduler<3> s(grid, fovea, r);
        EXPECT_EQ(drain(s), brute_force_order(grid, fovea, r)) << "rate " << r;
        EXPECT_TRUE(s.done());
    }
}

TEST(FovealScheduler, CompleteRateCountsFinishedShells) {
    const auto grid = volume_grid({64, 64, 64}, 4);
    const auto fovea = fovea_from_voxel({32, 32, 32});
    FovealScheduler<3> s(grid, fovea);
    const auto order = brute_force_order(grid, fovea, INFINITY);
    std::vector<ScheduledNode<3>> out;
    EXPECT_EQ(s.complete_rate(), 0);
    for (int r = 1; r <= 3; ++r) {
        const auto in_shell = std::count_if(order.begin(), order.end(), [&](const auto& n) {
            return n.rho_eff >= r - 1 && n.rho_eff < r;
        });
        s.next(out, static_cast<std::size_t>(in_shell));
        EXPECT_EQ(s.complete_rate(), r);
    }
    drain(s);
    EXPECT_GE(s.complete_rate(), 4);
}

TEST(FovealScheduler, RateRSizeIsAboutTheSumOfCubesNotNCubed) {
    const auto grid = volume_grid({512, 512, 512}, 5);
    const auto fovea = fovea_from_voxel({200, 300, 256});
    for (double r : {1.0, 2.0, 4.0, 8.0}) {
        FovealScheduler<3> s(grid, fovea, r);
        const auto n = drain(s, 100000).size();
        std::uint64_t bound = 0;
        for (int l = 0; l < grid.levels(); ++l) {
            std::uint64_t cube = 1;
            for (auto c : grid.counts[l]) cube *= std::min<std::uint64_t>(std::ceil(2 * r), c);
            bound += cube;
        }
        EXPECT_LE(n, bound) << "rate " << r;
        EXPECT_GE(n, bound / 2) << "rate " << r;
        EXPECT_LT(n, grid.total_nodes() / 100);
    }
}

TEST(FovealScheduler, FoveaMoveNeverRepeatsANodeAndKeepsParentsFirst) {
    const auto grid = volume_grid({90, 70, 50}, 4);
    FovealScheduler<3> s(grid, fovea_from_voxel({5, 5, 5}));
    std::vector<ScheduledNode<3>> out;
    s.next(out, 3000);
    s.set_fovea(fovea_from_voxel({80, 60, 40}));
    s.next(out, 5000);
    s.set_fovea(fovea_from_voxel({45, 10, 25}));
    while (s.next(out, 1000) > 0) {
    }
    ASSERT_EQ(out.size(), grid.total_nodes());
    std::map<std::tuple<int, std::int64_t, std::int64_t, std::int64_t>, std::size_t> at;
    for (std::size_t i = 0; i < out.size(); ++i) {
        const auto& n = out[i];
        EXPECT_TRUE(
            at.emplace(std::tuple{n.level, n.position[0], n.position[1], n.position[2]}, i).second)
            << "node sent twice";
    }
    for (std::size_t i = 0; i < out.size(); ++i) {
        const auto& n = out[i];
        if (n.level == 0) continue;
        const auto parent =
            at.at({n.level - 1, n.position[0] / 2, n.position[1] / 2, n.position[2] / 2});
        EXPECT_LT(parent, i) << "node before its parent";
    }
}

// The scheduler's remaining nodes, drained, are the brute-force order about `fovea` less what
// was sent `before`.
void expect_rest_in_brute_force_order(FovealScheduler<3>& s, const LevelGrid<3>& grid,
                                      const FoveaPoint<3>& fovea,
                                      const std::vector<ScheduledNode<3>>& before) {
    std::vector<ScheduledNode<3>> after;
    while (s.next(after, 1000) > 0) {
    }
    auto expected = brute_force_order(grid, fovea, INFINITY);
    std::erase_if(expected, [&](const auto& n) {
        return std::any_of(before.begin(), before.end(), [&](const auto& b) {
            return b.level == n.level && b.position == n.position;
        });
    });
    EXPECT_EQ(after, expected);
}

TEST(FovealScheduler, AfterAMoveUnsentNodesFollowTheNewFovea) {
    const auto grid = volume_grid({64, 64, 64}, 4);
    const auto first = fovea_from_voxel({3, 3, 3});
    const auto second = fovea_from_voxel({60, 60, 60});
    FovealScheduler<3> s(grid, first);
    std::vector<ScheduledNode<3>> before;
    s.next(before, 500);
    s.set_fovea(second);
    expect_rest_in_brute_force_order(s, grid, second, before);
}

TEST(FovealScheduler, AReAimSkipsWhatIsCompleteAndStillYieldsTheBruteForceOrder) {
    const auto grid = volume_grid({64, 64, 64}, 4);
    const auto first = fovea_from_voxel({30, 30, 30});
    FovealScheduler<3> s(grid, first, 6.0);
    std::vector<ScheduledNode<3>> before;
    while (s.next(before, 1000) > 0) {
    }
    // Near the old fovea, with parts of its shells complete and parts not.
    const auto second = fovea_from_voxel({35, 27, 30});
    s.set_stop_rate(INFINITY);
    s.set_fovea(second);
    expect_rest_in_brute_force_order(s, grid, second, before);
}

TEST(FovealScheduler, ReAimingCostsWhatIsUnsentNotWhatWasSent) {
    const auto grid = volume_grid({128, 128, 128}, 4);
    const auto fovea = fovea_from_voxel({64, 64, 64});
    FovealScheduler<3> s(grid, fovea);
    std::vector<ScheduledNode<3>> out;
    while (s.sent_count() < grid.total_nodes() / 2) s.next(out, 4096);
    // A flood of SetFovea at (nearly) the same point: each re-aim plus the next batch walks
    // about the shell in progress again (its surface), not the half of the volume already out,
    // every node of which a re-aim used to examine.
    for (int i = 0; i < 100; ++i) {
        const std::uint64_t work = s.work_count();
        s.set_fovea(i % 2 ? fovea : fovea_from_voxel({65, 64, 64}));
        out.clear();
        ASSERT_GT(s.next(out, 64), 0u);
        EXPECT_LT(s.work_count() - work, s.sent_count() / 5) << "re-aim " << i;
    }
}

TEST(FovealScheduler, RefusesANonPositiveStopRate) {
    EXPECT_THROW(FovealScheduler<3>(volume_grid({8, 8, 8}, 2), {1, 1, 1}, 0.0), UsageError);
}

}  // namespace
}  // namespace fovea::common
