#pragma once
// One local sub-problem of the line smoothing (thesis §4.3.2–4.3.3): a disc of radius r about
// a vertex. It is a sub-problem when at most two curve pieces pass through it and they meet
// at most once, properly (the caller has already made sure no line end point lies in it).
// Each piece with vertices inside the disc (a moving piece) gets candidate Bézier curves with
// the same two end points on the circle that keep the area it cuts from the disc
// (bezier_fit.hpp), each lowering the energy of its line; a chord piece — one segment passing
// through — stays. A combination of candidates is valid when the constraints of §4.3.2 hold:
// no new inner segment touches the piece itself or any other segment of the map (exact
// predicates, through the network's segment grid), the two pieces keep their crossings, and
// every region keeps its area within γ of its area before the smoothing.
//
// Internal to client/map: line_smoothing.cpp's pass driver builds one per disc it tries and
// splices the first valid combination in with apply_replacement().

#include <cstdint>
#include <vector>

#include "client/map/line_smoothing.hpp"
#include "client/map/smoothing/line_network.hpp"
#include "client/map/smoothing/original_index.hpp"

namespace fovea::client::map::smoothing {

/// Boundary points closer than this to the outside vertex before or after them would leave a
/// degenerate segment; such a disc is refused (the next pass centres discs elsewhere).
inline constexpr double min_outer_px = 1e-3;
/// Longest run of vertices inside one disc that is still treated as one piece.
inline constexpr std::size_t max_piece_vertices = 4096;
/// At most this many combinations of the two pieces' candidates are checked per disc.
inline constexpr int max_combinations = 8;

/// A curve piece through the disc. A moving piece has vertices first..last inside the disc,
/// entered from `before` and left to `after` (both outside); a chord piece is one segment
/// before→after with both ends outside. `in` and `out` are where it crosses the circle.
struct Piece {
    std::uint32_t line = 0;
    bool moving = false;
    std::uint32_t before = none, first = none, last = none, after = none;
    Point2 in, out;
    std::vector<Point2> inner_old;    ///< in, the inside vertices, out
    std::vector<std::uint32_t> segs;  ///< segment ids (start vertices) it covers, ascending
    double energy_old = 0;            ///< energy of before..after as they are
};

/// A replacement for a moving piece's inside vertices.
struct Candidate {
    std::vector<Point2> inner;  ///< in, samples, out
    std::vector<double> d2;     ///< squared distance of each to the original line
    double delta = 0;           ///< energy change of the line (< 0)
};

/// Which candidate each piece takes (an index into candidates(i), or −1: left as it is), and
/// the summed energy change.
struct Combination {
    double delta;
    int a;
    int b;
};

class DiscProblem {
  public:
    /// The disc of radius `r_px` (> 0) about `centre` in `network`; `original` and `params`
    /// as the smoothing's. Each reference must outlive the problem.
    DiscProblem(const LineNetwork& network, const OriginalIndex& original,
                const SmoothingParams& params, Point2 centre, double r_px);

    /// Collects the pieces of all lines through the disc; false when the disc is not a
    /// sub-problem (more than two pieces, a piece that cannot be cut at the circle, a piece
    /// that starts or ends inside).
    bool find_pieces();
    const std::vector<Piece>& pieces() const { return m_pieces; }
    bool has_moving_piece() const;
    /// False when two moving pieces of one line share a vertex of their energy windows (they
    /// cannot be scored apart).
    bool pieces_compatible() const;
    /// Counts the contacts between the two pieces (0 with one piece); false when they meet
    /// more than once or not properly (§4.3.2).
    bool contacts_allowed();

    /// Fits the candidates of every moving piece, in order of energy change.
    void make_candidates();
    const std::vector<Candidate>& candidates(std::size_t piece) const {
        return m_candidates[piece];
    }
    /// The combinations that lower the energy, most first, at most max_combinations.
    std::vector<Combination> combinations() const;
    /// The constraints of §4.3.2 for a combination.
    bool valid(const Combination& combo) const;

  private:
    bool inside(Point2 p) const;
    bool circle_params(Point2 a, Point2 b, double& t0, double& t1) const;
    std::uint32_t walk_to_first(std::uint32_t v) const;
    bool build_moving_piece(std::uint32_t v, Piece& piece) const;
    double window_energy(const Piece& piece, const std::vector<Point2>& mid,
                         const std::vector<double>& mid_d2) const;
    Point2 course_point(std::uint32_t v, bool back) const;
    void make_candidates(const Piece& piece, std::vector<Candidate>& result) const;
    int count_contacts(const std::vector<Point2>& inner_a, const std::vector<Point2>& inner_b,
                       bool& all_proper) const;
    bool simple_piece(const Piece& piece, const std::vector<Point2>& inner) const;
    bool clear_of_others(const std::vector<Point2>& inner,
                         const std::vector<std::uint32_t>& excluded) const;
    bool areas_within_gamma(const Candidate* const chosen[2]) const;

    const LineNetwork& m_net;
    const OriginalIndex& m_original;
    const SmoothingParams& m_params;
    Point2 m_c;
    double m_r;
    std::vector<Piece> m_pieces;
    std::vector<std::vector<Candidate>> m_candidates;
    int m_contacts_old = 0;
};

/// The change (pixels²) of line piece.line's shoelace contribution, taken about `centre`,
/// when the chain before..after is replaced by `inner`.
double contribution_change(const LineNetwork& network, Point2 centre, const Piece& piece,
                           const std::vector<Point2>& inner);

/// Splices `cand` into `network` in place of the piece's inside vertices (found in the disc
/// about `centre`), updates the region areas, and stamps the touched vertices with `pass`;
/// returns the new vertex on the circle where the piece leaves the disc.
std::uint32_t apply_replacement(LineNetwork& network, Point2 centre, const Piece& piece,
                                const Candidate& cand, int pass);

/// Whether vertex v is one of the piece's inside vertices.
bool piece_contains(const LineNetwork& network, const Piece& piece, std::uint32_t v);

}  // namespace fovea::client::map::smoothing
