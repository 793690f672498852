#include "common/foveal/foveal_scheduler.hpp"

#include <algorithm>
#include <cmath>

#include "common/util/errors.hpp"

namespace fovea::common {
namespace {

// The per-axis term of ρ. Every comparison against a shell bound goes through this one
// function, so the generated shells and the sort agree even where ρ lands on a bound.
inline double axis_distance(std::int64_t p, double block, double fovea) {
    return std::abs((static_cast<double>(p) + 0.5) * block - fovea) / block;
}

struct Interval {
    std::int64_t lo = 0, hi = -1;  // inclusive; empty when hi < lo
    bool contains(std::int64_t p) const { return p >= lo && p <= hi; }
};

// The positions p ∈ [0, n) with axis_distance(p) < limit: contiguous, since the distance falls
// then rises along the axis.
Interval axis_interval(std::int64_t n, double block, double fovea, double limit) {
    if (limit <= 0) return {};
    const double centre = fovea / block - 0.5;
    auto lo = static_cast<std::int64_t>(std::floor(centre - limit)) - 1;
    auto hi = static_cast<std::int64_t>(std::ceil(centre + limit)) + 1;
    lo = std::max<std::int64_t>(lo, 0);
    hi = std::min<std::int64_t>(hi, n - 1);
    while (lo <= hi && !(axis_distance(lo, block, fovea) < limit)) ++lo;
    while (hi >= lo && !(axis_distance(hi, block, fovea) < limit)) --hi;
    return {lo, hi};
}

}  // namespace

template <std::size_t D>
std::uint64_t LevelGrid<D>::total_nodes() const {
    std::uint64_t total = 0;
    for (const auto& c : counts) {
        std::uint64_t n = 1;
        for (auto v : c) n *= static_cast<std::uint64_t>(v);
        total += n;
    }
    return total;
}

template <std::size_t D>
double foveal_distance(const LevelGrid<D>& grid, int level,
                       const std::array<std::int64_t, D>& position, const FoveaPoint<D>& fovea) {
    double rho = 0;
    for (std::size_t i = 0; i < D; ++i) {
        rho = std::max(rho, axis_distance(position[i], grid.block_side[level], fovea[i]));
    }
    return rho;
}

template <std::size_t D>
double effective_foveal_distance(const LevelGrid<D>& grid, int level,
                                 std::array<std::int64_t, D> position, const FoveaPoint<D>& fovea) {
    double rho = foveal_distance(grid, level, position, fovea);
    for (int l = level - 1; l >= 0; --l) {
        for (auto& c : position) c /= 2;
        rho = std::max(rho, foveal_distance(grid, l, position, fovea));
    }
    return rho;
}

template <std::size_t D>
FovealScheduler<D>::FovealScheduler(LevelGrid<D> grid, const FoveaPoint<D>& fovea, double stop_rate)
    : m_grid(std::move(grid)), m_stop_rate(stop_rate) {
    FOVEA_CHECK(m_grid.counts.size() == m_grid.block_side.size());
    if (!(stop_rate > 0)) throw UsageError("stop rate must be > 0");
    m_sent_bits.resize(m_grid.counts.size());
    m_complete.resize(m_grid.counts.size());
    for (auto& box : m_complete) box.lo.fill(0), box.hi.fill(-1);
    for (int l = 0; l < m_grid.levels(); ++l) {
        std::uint64_t n = 1;
        for (auto v : m_grid.counts[l]) {
            FOVEA_CHECK(v >= 0);
            n *= static_cast<std::uint64_t>(v);
        }
        m_sent_bits[l].assign((n + 63) / 64, 0);
        m_total += n;
    }
    set_fovea(fovea);
}

template <std::size_t D>
void FovealScheduler<D>::set_fovea(const FoveaPoint<D>& fovea) {
    m_fovea = fovea;
    // The largest ρ about this fovea sits at a corner of some level's grid.
    m_max_rho = 0;
    for (int l = 0; l < m_grid.levels(); ++l) {
        for (std::size_t i = 0; i < D; ++i) {
            if (m_grid.counts[l][i] == 0) continue;
            const double b = m_grid.block_side[l];
            m_max_rho = std::max({m_max_rho, axis_distance(0, b, fovea[i]),
                                  axis_distance(m_grid.counts[l][i] - 1, b, fovea[i])});
        }
    }
    m_shell = 0;
    m_buffer.clear();
    m_cursor = 0;
    advance_past_empty_shells();
}

template <std::size_t D>
void FovealScheduler<D>::set_stop_rate(double stop_rate) {
    if (!(stop_rate > 0)) throw UsageError("stop rate must be > 0");
    m_stop_rate = stop_rate;
    set_fovea(m_fovea);
}

template <std::size_t D>
std::uint64_t FovealScheduler<D>::flat_index(int level,
                                             const std::array<std::int64_t, D>& p) const {
    const auto& n = m_grid.counts[level];
    std::uint64_t index = 0;
    for (int i = int(D) - 1; i >= 0; --i) index = index * n[i] + p[i];
    return index;
}

template <std::size_t D>
bool FovealScheduler<D>::is_sent(int level, const std::array<std::int64_t, D>& p) const {
    const std::uint64_t i = flat_index(level, p);
    return (m_sent_bits[level][i / 64] >> (i % 64)) & 1;
}

template <std::size_t D>
bool FovealScheduler<D>::Box::empty() const {
    for (std::size_t i = 0; i < D; ++i)
        if (hi[i] < lo[i]) return true;
    return false;
}

template <std::size_t D>
std::uint64_t FovealScheduler<D>::Box::size() const {
    if (empty()) return 0;
    std::uint64_t n = 1;
    for (std::size_t i = 0; i < D; ++i) n *= static_cast<std::uint64_t>(hi[i] - lo[i] + 1);
    return n;
}

template <std::size_t D>
bool FovealScheduler<D>::Box::contains(const Box& other) const {
    if (other.empty()) return true;
    if (empty()) return false;
    for (std::size_t i = 0; i < D; ++i)
        if (other.lo[i] < lo[i] || other.hi[i] > hi[i]) return false;
    return true;
}

// Called when every shell below `limit` about the current fovea has been yielded: then every
// node with ρ < limit is sent (for limit ≥ 1 the rate set holds its ancestors, header
// comment), which is one box per level. Only the larger of it and the box already known is
// kept, since a union of boxes is not a box.
template <std::size_t D>
void FovealScheduler<D>::note_complete(double limit) {
    if (!(limit >= 1)) return;
    for (int l = 0; l < m_grid.levels(); ++l) {
        Box box;
        for (std::size_t i = 0; i < D; ++i) {
            const Interval r =
                axis_interval(m_grid.counts[l][i], m_grid.block_side[l], m_fovea[i], limit);
            box.lo[i] = r.lo;
            box.hi[i] = r.hi;
        }
        if (box.size() > m_complete[l].size()) m_complete[l] = box;
    }
}

template <std::size_t D>
void FovealScheduler<D>::load_shell(int shell) {
    m_buffer.clear();
    m_cursor = 0;
    const double outer = std::min<double>(shell, m_stop_rate);
    const double inner = shell - 1;
    for (int l = 0; l < m_grid.levels(); ++l) {
        const double b = m_grid.block_side[l];
        std::array<Interval, D> out_range, in_range;
        bool empty = false;
        for (std::size_t i = 0; i < D; ++i) {
            out_range[i] = axis_interval(m_grid.counts[l][i], b, m_fovea[i], outer);
            in_range[i] = axis_interval(m_grid.counts[l][i], b, m_fovea[i], inner);
            empty |= out_range[i].hi < out_range[i].lo;
        }
        ++m_work;
        if (empty) continue;
        const Box& complete = m_complete[l];
        {
            Box outer_box;
            for (std::size_t i = 0; i < D; ++i) {
                outer_box.lo[i] = out_range[i].lo;
                outer_box.hi[i] = out_range[i].hi;
            }
            if (complete.contains(outer_box)) continue;
        }
        // Walk the outer box axis by axis, highest axis outermost; on the last (x) axis, when
        // every other coordinate is inside the inner box, step over the inner interval.
        std::array<std::int64_t, D> p{};
        auto emit = [&](const std::array<std::int64_t, D>& q) {
            if (is_sent(l, q)) return;
            // ρ ≥ ½ implies ρ_eff = ρ (header comment), so only the few nodes nearest the
            // fovea need their ancestors walked.
            const double rho = foveal_distance(m_grid, l, q, m_fovea);
            const double rho_eff =
                rho >= 0.5 ? rho : effective_foveal_distance(m_grid, l, q, m_fovea);
            if (rho_eff < m_stop_rate) m_buffer.push_back({l, q, rho_eff});
        };
        // Inside the complete box the walk steps over its interval on any axis whose lower
        // axes the outer box keeps inside it too: that whole slab is sent.
        std::array<bool, D> lower_inside{};
        lower_inside[0] = true;
        for (std::size_t i = 1; i < D; ++i) {
            lower_inside[i] = lower_inside[i - 1] && out_range[i - 1].lo >= complete.lo[i - 1] &&
                              out_range[i - 1].hi <= complete.hi[i - 1];
        }
        auto walk = [&](auto&& self, int axis, bool all_inner, bool all_complete) -> void {
            const Interval& o = out_range[axis];
            const Interval done_range{complete.lo[axis], complete.hi[axis]};
            const bool skip_done = all_complete && lower_inside[axis];
            if (axis == 0) {
                const Interval& in = in_range[0];
                for (std::int64_t x = o.lo; x <= o.hi; ++x) {
                    if (all_inner && in.contains(x)) {
                        x = in.hi;  // the loop's ++x steps past the inner interval
                        continue;
                    }
                    if (skip_done && done_range.contains(x)) {
                        x = done_range.hi;
                        continue;
                    }
                    ++m_work;
                    p[0] = x;
                    emit(p);
                }
                return;
            }
            for (std::int64_t c = o.lo; c <= o.hi; ++c) {
                if (skip_done && done_range.contains(c)) {
                    c = done_range.hi;
                    continue;
                }
                ++m_work;
                p[axis] = c;
                self(self, axis - 1, all_inner && in_range[axis].contains(c),
                     all_complete && done_range.contains(c));
            }
        };
        walk(walk, int(D) - 1, true, !complete.empty());
    }
    std::sort(m_buffer.begin(), m_buffer.end(), [](const auto& a, const auto& b) {
        if (a.rho_eff != b.rho_eff) return a.rho_eff < b.rho_eff;
        if (a.level != b.level) return a.level < b.level;
        for (int i = int(D) - 1; i >= 0; --i) {
            if (a.position[i] != b.position[i]) return a.position[i] < b.position[i];
        }
        return false;
    });
}

template <std::size_t D>
void FovealScheduler<D>::advance_past_empty_shells() {
    while (m_cursor >= m_buffer.size()) {
        if (m_shell >= 1) note_complete(std::min<double>(m_shell, m_stop_rate));
        const int next_shell = m_shell + 1;
        if (m_sent_count == m_total || next_shell - 1 >= m_stop_rate ||
            next_shell - 1 > m_max_rho) {
            m_buffer.clear();
            m_cursor = 0;
            return;
        }
        m_shell = next_shell;
        load_shell(m_shell);
    }
}

template <std::size_t D>
bool FovealScheduler<D>::done() {
    advance_past_empty_shells();
    return m_cursor >= m_buffer.size();
}

template <std::size_t D>
int FovealScheduler<D>::complete_rate() {
    if (done()) {
        // Everything below the stop rate (or everything) is out.
        const double limit = std::min(m_stop_rate, std::floor(m_max_rho) + 1);
        return static_cast<int>(std::floor(limit));
    }
    return m_shell - 1;
}

template <std::size_t D>
std::size_t FovealScheduler<D>::next(std::vector<ScheduledNode<D>>& out, std::size_t max_nodes) {
    std::size_t appended = 0;
    while (appended < max_nodes) {
        advance_past_empty_shells();
        if (m_cursor >= m_buffer.size()) break;
        const auto& node = m_buffer[m_cursor++];
        const std::uint64_t i = flat_index(node.level, node.position);
        std::uint64_t& word = m_sent_bits[node.level][i / 64];
        const std::uint64_t bit = std::uint64_t{1} << (i % 64);
        if (word & bit) continue;
        word |= bit;
        ++m_sent_count;
        out.push_back(node);
        ++appended;
    }
    return appended;
}

template struct LevelGrid<2>;
template struct LevelGrid<3>;
template class FovealScheduler<2>;
template class FovealScheduler<3>;
template double foveal_distance(const LevelGrid<2>&, int, const std::array<std::int64_t, 2>&,
                                const FoveaPoint<2>&);
template double foveal_distance(const LevelGrid<3>&, int, const std::array<std::int64_t, 3>&,
                                const FoveaPoint<3>&);
template double effective_foveal_distance(const LevelGrid<2>&, int, std::array<std::int64_t, 2>,
                                          const FoveaPoint<2>&);
template double effective_foveal_distance(const LevelGrid<3>&, int, std::array<std::int64_t, 3>,
                                          const FoveaPoint<3>&);

}  // namespace fovea::common
