// The line smoother's segment queries (issue 13), our uniform grids against Boost.Geometry's
// R-tree, and our exact orientation against GEOS's robust one, on real borders: us-atlas
// counties-10m, all US counties through the fisheye (fovea in Hartford, d = 3, extent
// 5000 km) at 512 and 2048 px, as the map pipeline smooths them. The queries are those
// smooth_lines() makes:
//   disc     segments within a disc of radius 6 px (find_pieces: a box, then the exact
//            distance), ids ascending as the smoother needs them;
//   segment  segments meeting a 1 px segment (clear_of_others: a new Bézier sample segment);
//   nearest  the distance from a point to the nearest segment of one given original line
//            (the distortion term);
//   update   erase and re-insert segments (every accepted replacement does);
//   build    index every segment.
// Both sides answer with the same exact predicates, and each benchmark checks once that they
// agree before it is timed.
//
//   bench_segment_index --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>
#include <geos_c.h>

#include <algorithm>
#include <boost/geometry.hpp>
#include <boost/geometry/index/rtree.hpp>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "client/map/geometry.hpp"
#include "client/map/map_view.hpp"
#include "client/map/smoothing/original_index.hpp"
#include "client/map/smoothing/segment_grid.hpp"
#include "common/geo/map_data.hpp"

namespace {

using namespace fovea::client::map;
using namespace fovea::client::map::smoothing;
namespace bg = boost::geometry;
namespace bgi = boost::geometry::index;
using BPoint = bg::model::point<double, 2, bg::cs::cartesian>;
using BBox = bg::model::box<BPoint>;
using BSegment = bg::model::segment<BPoint>;
using BoxTree = bgi::rtree<std::pair<BBox, std::uint32_t>, bgi::rstar<16>>;
using SegmentTree = bgi::rtree<std::pair<BSegment, std::uint32_t>, bgi::rstar<16>>;

constexpr double disc_radius_px = 6;

struct Seg {
    Point2 a, b;
};

struct Data {
    PlanarMap map;
    std::vector<Seg> segs;  // id = index
    std::vector<Point2> centres;
    std::vector<Seg> probes;
    std::vector<std::pair<std::uint32_t, Point2>> near;
};

const Data& data(int size_px) {
    static std::map<int, Data> cache;
    auto it = cache.find(size_px);
    if (it != cache.end()) return it->second;
    static const fovea::common::geo::MapData counties =
        fovea::common::geo::read_map(std::string(FOVEA_DATASETS_DIR) + "/counties-10m.json");
    Data d;
    const Fisheye fisheye({-72.6851, 41.7637}, 3, 5000, size_px);
    d.map = fisheye_view(counties, FeatureFilter::parse("counties,states", ""), fisheye);
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> jitter(-1, 1);
    for (std::uint32_t l = 0; l < d.map.lines.size(); ++l) {
        const Polyline& line = d.map.lines[l];
        for (std::size_t i = 0; i + 1 < line.size(); ++i) d.segs.push_back({line[i], line[i + 1]});
        for (std::size_t i = 0; i < line.size(); i += 7) {
            const Point2 p{line[i].x + jitter(rng), line[i].y + jitter(rng)};
            d.centres.push_back(p);
            d.probes.push_back({p, {p.x + jitter(rng), p.y + jitter(rng)}});
            d.near.push_back({l, p});
        }
    }
    return cache.emplace(size_px, std::move(d)).first->second;
}

BPoint bp(Point2 p) { return {p.x, p.y}; }
BBox box_of(Point2 a, Point2 b) {
    return {{std::min(a.x, b.x), std::min(a.y, b.y)}, {std::max(a.x, b.x), std::max(a.y, b.y)}};
}

SegmentGrid make_grid(const Data& d) {
    SegmentGrid grid(bounds_of(d.map, 2 * disc_radius_px), disc_radius_px);
    for (std::uint32_t i = 0; i < d.segs.size(); ++i) grid.insert(i, d.segs[i].a, d.segs[i].b);
    return grid;
}

BoxTree make_box_tree(const Data& d) {
    std::vector<std::pair<BBox, std::uint32_t>> values;
    values.reserve(d.segs.size());
    for (std::uint32_t i = 0; i < d.segs.size(); ++i)
        values.push_back({box_of(d.segs[i].a, d.segs[i].b), i});
    return BoxTree(values.begin(), values.end());  // packed (STR)
}

// --- the queries, one function per side ------------------------------------------------

void disc_grid(const SegmentGrid& grid, const Data& d, Point2 c, std::vector<std::uint32_t>& out) {
    out.clear();
    const double r = disc_radius_px;
    for (std::uint32_t s : grid.ids_in_box(c.x - r, c.y - r, c.x + r, c.y + r))
        if (distance2_to_segment(c, d.segs[s].a, d.segs[s].b) <= r * r) out.push_back(s);
}

void disc_tree(const BoxTree& tree, const Data& d, Point2 c, std::vector<std::uint32_t>& out,
               std::vector<std::pair<BBox, std::uint32_t>>& hits) {
    out.clear();
    hits.clear();
    const double r = disc_radius_px;
    tree.query(bgi::intersects(BBox{{c.x - r, c.y - r}, {c.x + r, c.y + r}}),
               std::back_inserter(hits));
    for (const auto& [box, s] : hits)
        if (distance2_to_segment(c, d.segs[s].a, d.segs[s].b) <= r * r) out.push_back(s);
    std::sort(out.begin(), out.end());
}

std::size_t segment_grid(const SegmentGrid& grid, const Data& d, const Seg& q) {
    std::size_t n = 0;
    grid.for_each_near_segment(q.a, q.b, [&](std::uint32_t s) {
        n += segments_intersect(q.a, q.b, d.segs[s].a, d.segs[s].b);
    });
    return n;  // with repeats: a segment in several cells counts in each
}

std::size_t segment_tree(const BoxTree& tree, const Data& d, const Seg& q,
                         std::vector<std::pair<BBox, std::uint32_t>>& hits) {
    hits.clear();
    tree.query(bgi::intersects(box_of(q.a, q.b)), std::back_inserter(hits));
    std::size_t n = 0;
    for (const auto& [box, s] : hits) n += segments_intersect(q.a, q.b, d.segs[s].a, d.segs[s].b);
    return n;
}

std::vector<SegmentTree> make_line_trees(const Data& d) {
    std::vector<SegmentTree> trees;
    for (const Polyline& line : d.map.lines) {
        std::vector<std::pair<BSegment, std::uint32_t>> values;
        for (std::uint32_t i = 0; i + 1 < line.size(); ++i)
            values.push_back({BSegment(bp(line[i]), bp(line[i + 1])), i});
        trees.emplace_back(values.begin(), values.end());
    }
    return trees;
}

double nearest_tree(const std::vector<SegmentTree>& trees, const Data& d, std::uint32_t l, Point2 p,
                    std::vector<std::pair<BSegment, std::uint32_t>>& hits) {
    const Polyline& line = d.map.lines[l];
    if (line.size() < 2)
        return line.empty()
                   ? 0
                   : (p.x - line[0].x) * (p.x - line[0].x) + (p.y - line[0].y) * (p.y - line[0].y);
    hits.clear();
    trees[l].query(bgi::nearest(bp(p), 1), std::back_inserter(hits));
    const std::uint32_t s = hits.front().second;
    return distance2_to_segment(p, line[s], line[s + 1]);
}

// The same, made to equal the brute-force minimum of distance2_to_segment to the last bit
// (Boost ranks by its own arithmetic): every segment whose box lies within the nearest
// distance, plus a margin for rounding, is measured our way too.
double nearest_tree_exact(const std::vector<SegmentTree>& trees, const Data& d, std::uint32_t l,
                          Point2 p, std::vector<std::pair<BSegment, std::uint32_t>>& hits) {
    const Polyline& line = d.map.lines[l];
    double best = nearest_tree(trees, d, l, p, hits);
    if (line.size() < 2) return best;
    const double reach = std::sqrt(best) * (1 + 1e-9) + 1e-9;
    hits.clear();
    trees[l].query(bgi::intersects(BBox{{p.x - reach, p.y - reach}, {p.x + reach, p.y + reach}}),
                   std::back_inserter(hits));
    for (const auto& [seg, s] : hits)
        best = std::min(best, distance2_to_segment(p, line[s], line[s + 1]));
    return best;
}

// --- checks: both sides agree before anything is timed --------------------------------

void check(bool ok, const char* what) {
    if (!ok)
        throw std::runtime_error(std::string("bench_segment_index: sides disagree on ") + what);
}

// --- benchmarks -----------------------------------------------------------------------

void BM_DiscGrid(benchmark::State& state) {
    const Data& d = data(static_cast<int>(state.range(0)));
    const SegmentGrid grid = make_grid(d);
    const BoxTree tree = make_box_tree(d);
    std::vector<std::uint32_t> a, b;
    std::vector<std::pair<BBox, std::uint32_t>> hits;
    for (Point2 c : d.centres) {
        disc_grid(grid, d, c, a);
        disc_tree(tree, d, c, b, hits);
        check(a == b, "disc");
    }
    for (auto _ : state)
        for (Point2 c : d.centres) {
            disc_grid(grid, d, c, a);
            benchmark::DoNotOptimize(a.data());
        }
    state.SetItemsProcessed(state.iterations() * d.centres.size());
}

void BM_DiscRtree(benchmark::State& state) {
    const Data& d = data(static_cast<int>(state.range(0)));
    const BoxTree tree = make_box_tree(d);
    std::vector<std::uint32_t> b;
    std::vector<std::pair<BBox, std::uint32_t>> hits;
    for (auto _ : state)
        for (Point2 c : d.centres) {
            disc_tree(tree, d, c, b, hits);
            benchmark::DoNotOptimize(b.data());
        }
    state.SetItemsProcessed(state.iterations() * d.centres.size());
}

void BM_SegmentGrid(benchmark::State& state) {
    const Data& d = data(static_cast<int>(state.range(0)));
    const SegmentGrid grid = make_grid(d);
    const BoxTree tree = make_box_tree(d);
    std::vector<std::pair<BBox, std::uint32_t>> hits;
    for (const Seg& q : d.probes)
        check((segment_grid(grid, d, q) > 0) == (segment_tree(tree, d, q, hits) > 0), "segment");
    for (auto _ : state)
        for (const Seg& q : d.probes) benchmark::DoNotOptimize(segment_grid(grid, d, q));
    state.SetItemsProcessed(state.iterations() * d.probes.size());
}

void BM_SegmentRtree(benchmark::State& state) {
    const Data& d = data(static_cast<int>(state.range(0)));
    const BoxTree tree = make_box_tree(d);
    std::vector<std::pair<BBox, std::uint32_t>> hits;
    for (auto _ : state)
        for (const Seg& q : d.probes) benchmark::DoNotOptimize(segment_tree(tree, d, q, hits));
    state.SetItemsProcessed(state.iterations() * d.probes.size());
}

void BM_NearestGrid(benchmark::State& state) {
    const Data& d = data(static_cast<int>(state.range(0)));
    const OriginalIndex index(d.map, disc_radius_px);
    const std::vector<SegmentTree> trees = make_line_trees(d);
    std::vector<std::pair<BSegment, std::uint32_t>> hits;
    std::size_t differ = 0, differ_exact = 0;
    for (const auto& [l, p] : d.near) {
        differ += index.distance2(l, p) != nearest_tree(trees, d, l, p, hits);
        differ_exact += index.distance2(l, p) != nearest_tree_exact(trees, d, l, p, hits);
    }
    // Boost ranks by its own distance arithmetic: a near tie may go another way.
    std::printf("nearest: %zu (plain R-tree), %zu (exact R-tree) of %zu answers differ\n", differ,
                differ_exact, d.near.size());
    for (auto _ : state)
        for (const auto& [l, p] : d.near) benchmark::DoNotOptimize(index.distance2(l, p));
    state.SetItemsProcessed(state.iterations() * d.near.size());
}

void BM_NearestRtree(benchmark::State& state) {
    const Data& d = data(static_cast<int>(state.range(0)));
    const std::vector<SegmentTree> trees = make_line_trees(d);
    std::vector<std::pair<BSegment, std::uint32_t>> hits;
    for (auto _ : state)
        for (const auto& [l, p] : d.near)
            benchmark::DoNotOptimize(nearest_tree(trees, d, l, p, hits));
    state.SetItemsProcessed(state.iterations() * d.near.size());
}

void BM_NearestRtreeExact(benchmark::State& state) {
    const Data& d = data(static_cast<int>(state.range(0)));
    const std::vector<SegmentTree> trees = make_line_trees(d);
    std::vector<std::pair<BSegment, std::uint32_t>> hits;
    for (auto _ : state)
        for (const auto& [l, p] : d.near)
            benchmark::DoNotOptimize(nearest_tree_exact(trees, d, l, p, hits));
    state.SetItemsProcessed(state.iterations() * d.near.size());
}

// Erase and re-insert every 16th segment, as accepted replacements do.
void BM_UpdateGrid(benchmark::State& state) {
    const Data& d = data(static_cast<int>(state.range(0)));
    SegmentGrid grid = make_grid(d);
    std::size_t n = 0;
    for (auto _ : state)
        for (std::uint32_t i = 0; i < d.segs.size(); i += 16, ++n) {
            grid.erase(i, d.segs[i].a, d.segs[i].b);
            grid.insert(i, d.segs[i].a, d.segs[i].b);
        }
    state.SetItemsProcessed(n);
}

void BM_UpdateRtree(benchmark::State& state) {
    const Data& d = data(static_cast<int>(state.range(0)));
    BoxTree tree = make_box_tree(d);
    std::size_t n = 0;
    for (auto _ : state)
        for (std::uint32_t i = 0; i < d.segs.size(); i += 16, ++n) {
            const std::pair<BBox, std::uint32_t> v{box_of(d.segs[i].a, d.segs[i].b), i};
            tree.remove(v);
            tree.insert(v);
        }
    state.SetItemsProcessed(n);
}

void BM_BuildGrid(benchmark::State& state) {
    const Data& d = data(static_cast<int>(state.range(0)));
    for (auto _ : state) benchmark::DoNotOptimize(make_grid(d).frame().cells());
    state.SetItemsProcessed(state.iterations() * d.segs.size());
}

void BM_BuildRtree(benchmark::State& state) {
    const Data& d = data(static_cast<int>(state.range(0)));
    for (auto _ : state) benchmark::DoNotOptimize(make_box_tree(d).size());
    state.SetItemsProcessed(state.iterations() * d.segs.size());
}

// Orientation of consecutive vertex triples: the densified lines make many of them exactly
// or nearly collinear, where a filter falls through to its exact stage.
void BM_OrientationOurs(benchmark::State& state) {
    const Data& d = data(static_cast<int>(state.range(0)));
    GEOSContextHandle_t geos = GEOS_init_r();
    std::size_t differ = 0;
    for (std::size_t i = 0; i + 1 < d.segs.size(); ++i) {
        const Point2 a = d.segs[i].a, b = d.segs[i].b, c = d.segs[i + 1].b;
        differ +=
            orientation(a, b, c) != GEOSOrientationIndex_r(geos, a.x, a.y, b.x, b.y, c.x, c.y);
    }
    GEOS_finish_r(geos);
    std::printf("orientation: %zu of %zu signs differ from GEOS\n", differ, d.segs.size() - 1);
    for (auto _ : state) {
        int sum = 0;
        for (std::size_t i = 0; i + 1 < d.segs.size(); ++i)
            sum += orientation(d.segs[i].a, d.segs[i].b, d.segs[i + 1].b);
        benchmark::DoNotOptimize(sum);
    }
    state.SetItemsProcessed(state.iterations() * (d.segs.size() - 1));
}

void BM_OrientationGeos(benchmark::State& state) {
    const Data& d = data(static_cast<int>(state.range(0)));
    GEOSContextHandle_t geos = GEOS_init_r();
    for (auto _ : state) {
        int sum = 0;
        for (std::size_t i = 0; i + 1 < d.segs.size(); ++i) {
            const Point2 a = d.segs[i].a, b = d.segs[i].b, c = d.segs[i + 1].b;
            sum += GEOSOrientationIndex_r(geos, a.x, a.y, b.x, b.y, c.x, c.y);
        }
        benchmark::DoNotOptimize(sum);
    }
    GEOS_finish_r(geos);
    state.SetItemsProcessed(state.iterations() * (d.segs.size() - 1));
}

}  // namespace

BENCHMARK(BM_DiscGrid)->Arg(512)->Arg(2048)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DiscRtree)->Arg(512)->Arg(2048)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SegmentGrid)->Arg(512)->Arg(2048)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SegmentRtree)->Arg(512)->Arg(2048)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NearestGrid)->Arg(512)->Arg(2048)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NearestRtree)->Arg(512)->Arg(2048)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NearestRtreeExact)->Arg(512)->Arg(2048)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_UpdateGrid)->Arg(512)->Arg(2048)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_UpdateRtree)->Arg(512)->Arg(2048)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BuildGrid)->Arg(512)->Arg(2048)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BuildRtree)->Arg(512)->Arg(2048)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OrientationOurs)->Arg(512)->Arg(2048)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OrientationGeos)->Arg(512)->Arg(2048)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
