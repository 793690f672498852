#pragma once
// The foveal order: nodes (or map tiles) in growing foveal distance (DESIGN.md §3; the 0-1
// mask of thesis §2.2.1), generic over 2-D and 3-D.
//
// A node (ℓ, p) refines a block of side b_ℓ base units (voxels, or finest-zoom tiles) whose
// centre is c = (p + ½)·b_ℓ. Its foveal distance is the Chebyshev distance to the fovea γ in
// units of its own block:
//
//     ρ(ℓ, p) = maxᵢ |cᵢ − γᵢ| / b_ℓ
//
// so the rate-r set is a cube about 2r blocks wide at every level. ρ_eff is the max of ρ over
// a node and its ancestors; nodes stream in increasing ρ_eff, ties coarser level first, then
// z, y, x. Shell k holds the nodes with k−1 ≤ ρ_eff < k. Shells are generated directly, one
// cube shell per level, and only a shell's own nodes are ever sorted.
//
// Why shells by ρ are shells by ρ_eff: a parent's centre is b_ℓ/2 from its child's on each
// axis, so ρ(parent) ≤ ρ/2 + ¼. Hence ρ ≥ ½ gives ρ(parent) ≤ ρ, and ρ < ½ keeps every
// ancestor below ½. So ρ_eff = ρ wherever ρ ≥ ½, and ρ < r implies every ancestor's ρ < r for
// r ≥ ½ (the rate-r set holds its ancestors for free; the tests check it).

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

namespace fovea::common {

/// A level-indexed family of grids: level ℓ has counts[ℓ] nodes per axis, each refining a
/// block of block_side[ℓ] base units. Level 0 is the coarsest.
template <std::size_t D>
struct LevelGrid {
    std::vector<std::array<std::int64_t, D>> counts;
    std::vector<double> block_side;

    int levels() const { return static_cast<int>(counts.size()); }
    /// Total nodes over all levels.
    std::uint64_t total_nodes() const;
};

/// A fovea in base units (for volumes: continuous voxel coordinates of the full grid, voxel i
/// spanning [i, i+1)).
template <std::size_t D>
using FoveaPoint = std::array<double, D>;

/// One scheduled node.
template <std::size_t D>
struct ScheduledNode {
    int level = 0;
    std::array<std::int64_t, D> position{};
    double rho_eff = 0;  ///< effective foveal distance at the fovea it was scheduled for
    bool operator==(const ScheduledNode&) const = default;
};

/// ρ(ℓ, p) of a node about `fovea`.
template <std::size_t D>
double foveal_distance(const LevelGrid<D>& grid, int level,
                       const std::array<std::int64_t, D>& position, const FoveaPoint<D>& fovea);

/// ρ_eff(ℓ, p): the max of ρ over the node and its ancestors (ℓ−1, ⌊p/2⌋), ….
template <std::size_t D>
double effective_foveal_distance(const LevelGrid<D>& grid, int level,
                                 std::array<std::int64_t, D> position, const FoveaPoint<D>& fovea);

/// Streams a LevelGrid's nodes in foveal order. Each node is yielded at most once over the
/// scheduler's life, across fovea moves. Memory: one bit per node plus the current shell.
/// Thread safety: none; one session owns one scheduler.
template <std::size_t D>
class FovealScheduler {
  public:
    /// `stop_rate` > 0: nodes with ρ_eff ≥ stop_rate are not yielded (infinity: all nodes).
    FovealScheduler(LevelGrid<D> grid, const FoveaPoint<D>& fovea,
                    double stop_rate = std::numeric_limits<double>::infinity());

    /// Appends up to `max_nodes` next nodes to `out`; returns how many were appended (0 once
    /// done()).
    std::size_t next(std::vector<ScheduledNode<D>>& out, std::size_t max_nodes);

    /// Moves the fovea: what is still unsent is re-ordered around the new point, starting again
    /// from shell 1; nothing already yielded is yielded again, and ancestors still come first.
    void set_fovea(const FoveaPoint<D>& fovea);
    void set_stop_rate(double stop_rate);

    /// True when every node with ρ_eff < stop_rate about the current fovea has been yielded.
    bool done();
    /// The shell being yielded now (1-based).
    int current_shell() const { return m_shell; }
    /// The largest integer r such that every node with ρ_eff < r about the current fovea has
    /// been yielded: shells 1..r are complete.
    int complete_rate();

    const FoveaPoint<D>& fovea() const { return m_fovea; }
    const LevelGrid<D>& grid() const { return m_grid; }
    double stop_rate() const { return m_stop_rate; }
    std::uint64_t sent_count() const { return m_sent_count; }
    std::uint64_t total_count() const { return m_total; }
    bool is_sent(int level, const std::array<std::int64_t, D>& position) const;
    /// Positions and levels examined while loading shells, over the scheduler's life: the work
    /// a re-aim costs, so tests can bound it without a clock.
    std::uint64_t work_count() const { return m_work; }

  private:
    // A box of one level's grid whose every node has been yielded; empty when lo > hi.
    struct Box {
        std::array<std::int64_t, D> lo{}, hi{};
        bool empty() const;
        std::uint64_t size() const;
        bool contains(const Box& other) const;
    };
    void note_complete(double limit);
    void load_shell(int shell);
    void advance_past_empty_shells();
    std::uint64_t flat_index(int level, const std::array<std::int64_t, D>& position) const;

    LevelGrid<D> m_grid;
    FoveaPoint<D> m_fovea{};
    double m_stop_rate;
    double m_max_rho = 0;  // largest ρ any node has about the current fovea
    std::vector<std::vector<std::uint64_t>> m_sent_bits;
    std::uint64_t m_sent_count = 0;
    std::uint64_t m_total = 0;
    int m_shell = 0;
    std::vector<ScheduledNode<D>> m_buffer;  // the current shell, sorted
    std::size_t m_cursor = 0;
    // Per level, the largest box known to be fully sent. A re-aim skips every part of a shell
    // inside it, so moving the fovea costs what is still unsent, not what was sent already.
    std::vector<Box> m_complete;
    std::uint64_t m_work = 0;
};

}  // namespace fovea::common
