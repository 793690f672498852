// Topology-preserving line smoothing: thesis §4.3 (main idea §4.3.1, algorithm flow §4.3.2,
// local smoothing in the sub-problem §4.3.3, area preserving on open curves §4.3.4).
//
// The energy (see smoothing_energy in the header) is a discrete ∫ (w_c κ² + w_d d²) ds per
// line. The smoothing lowers it by local sub-problems: a pass walks every line and centres a
// disc of radius r at vertices about r apart (by arc length; odd and even passes are offset by
// r/2 so the discs of consecutive passes overlap differently). A disc is a sub-problem when no
// line end point lies in it, at most two curve pieces pass through it and they meet at most
// once, properly (§4.3.2). Each piece that has vertices inside the disc is a candidate for a
// cubic Bézier curve with the same two end points on the circle, whose tangent handles are
// chosen so that the signed area between the curve and the chord of the circle — hence the
// area the piece cuts off from the disc, for a closed or an open curve alike (§4.3.4) — is the
// same as before (§4.3.3). A replacement is kept only if the energy of the affected lines
// falls, no new contact with any segment appears (exact predicates, through a uniform grid of
// the current segments), the crossings of the two pieces stay as they were, and every region
// bounded by the line keeps its area within γ of its original area.
//
// Everything runs in one thread in a fixed order (lines by index, vertices along the line),
// and every container that is iterated is ordered, so the output depends only on the input.

#include "client/map/line_smoothing.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>

#include "client/map/geometry.hpp"
#include "common/util/errors.hpp"

namespace fovea::client::map {
namespace {

constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
/// The longest segment a sampled Bézier curve may have: the lines are drawn as polylines and
/// the fisheye densifies to one pixel, so the smoothing keeps that resolution.
constexpr double max_segment_px = 1;
/// Boundary points closer than this to the outside vertex before or after them would leave a
/// degenerate segment; such a disc is skipped (the next pass centres discs elsewhere).
constexpr double min_outer_px = 1e-3;
/// A disc is skipped when a line end point lies within r plus this margin of its centre.
constexpr double end_point_margin_px = 1e-2;
/// Longest run of vertices inside one disc that is still treated as one piece.
constexpr std::size_t max_piece_vertices = 4096;
/// Fixed handle lengths tried besides the symmetric one, as fractions of the chord.
constexpr std::array<double, 2> handle_fractions{0.2, 0.4};
/// Largest handle length, as a multiple of the chord.
constexpr double max_handle_fraction = 2;
/// At most this many combinations of the two pieces' candidates are checked per disc.
constexpr int max_combinations = 8;
/// Cells a grid may have; a larger map gets larger cells.
constexpr double max_cells = 4.0 * 1024 * 1024;
/// Rings of cells the nearest-segment search visits before it scans the line's segments.
constexpr int max_rings = 6;

double cross(Point2 a, Point2 b) { return a.x * b.y - a.y * b.x; }
Point2 sub(Point2 a, Point2 b) { return {a.x - b.x, a.y - b.y}; }
double norm(Point2 a) { return std::hypot(a.x, a.y); }
double dist(Point2 a, Point2 b) { return norm(sub(a, b)); }
double dist2(Point2 a, Point2 b) {
    const Point2 d = sub(a, b);
    return d.x * d.x + d.y * d.y;
}

struct Box {
    double x0 = std::numeric_limits<double>::infinity();
    double y0 = std::numeric_limits<double>::infinity();
    double x1 = -std::numeric_limits<double>::infinity();
    double y1 = -std::numeric_limits<double>::infinity();
    void add(Point2 p) {
        x0 = std::min(x0, p.x);
        y0 = std::min(y0, p.y);
        x1 = std::max(x1, p.x);
        y1 = std::max(y1, p.y);
    }
};

// A uniform grid over a box; coordinates outside it fall into the border cells (clamped),
// which keeps every query conservative: two shapes that meet always share a cell.
class GridFrame {
  public:
    GridFrame() = default;
    GridFrame(Box bounds, double cell) {
        if (!(bounds.x0 <= bounds.x1)) bounds = Box{0, 0, 1, 1};
        const double w = std::max(bounds.x1 - bounds.x0, 1.0);
        const double h = std::max(bounds.y1 - bounds.y0, 1.0);
        m_cell = std::max({cell, std::sqrt(w * h / max_cells), 1e-3});
        m_x0 = bounds.x0;
        m_y0 = bounds.y0;
        m_nx = static_cast<int>(std::floor(w / m_cell)) + 1;
        m_ny = static_cast<int>(std::floor(h / m_cell)) + 1;
    }
    int nx() const { return m_nx; }
    int ny() const { return m_ny; }
    double cell() const { return m_cell; }
    std::size_t cells() const { return static_cast<std::size_t>(m_nx) * m_ny; }
    int col(double x) const { return clamp_index((x - m_x0) / m_cell, m_nx); }
    int row(double y) const { return clamp_index((y - m_y0) / m_cell, m_ny); }
    std::size_t index(int i, int j) const { return static_cast<std::size_t>(j) * m_nx + i; }

    /// Calls f(cell) for every cell whose square meets the box (clamped).
    template <class F>
    void for_each_cell_of_box(double x0, double y0, double x1, double y1, F&& f) const {
        const int i0 = col(x0), i1 = col(x1), j0 = row(y0), j1 = row(y1);
        for (int j = j0; j <= j1; ++j)
            for (int i = i0; i <= i1; ++i) f(index(i, j));
    }

    /// Calls f(cell) for every cell the segment [a, b] meets, widened by a small margin so
    /// rounding in the row-by-row clipping never drops a cell.
    template <class F>
    void for_each_cell_of_segment(Point2 a, Point2 b, F&& f) const {
        constexpr double margin = 1e-6;
        const double ymin = std::min(a.y, b.y) - margin;
        const double ymax = std::max(a.y, b.y) + margin;
        const double xmin = std::min(a.x, b.x) - margin;
        const double xmax = std::max(a.x, b.x) + margin;
        const int j0 = row(ymin), j1 = row(ymax);
        const double dy = b.y - a.y;
        for (int j = j0; j <= j1; ++j) {
            // The segment's y range clipped to the row (border rows reach to infinity).
            const double band_lo = j == 0 ? ymin : m_y0 + j * m_cell;
            const double band_hi = j == m_ny - 1 ? ymax : m_y0 + (j + 1) * m_cell;
            const double lo = std::clamp(band_lo, ymin, ymax);
            const double hi = std::clamp(band_hi, ymin, ymax);
            double xa = xmin;
            double xb = xmax;
            if (dy != 0) {
                const double ta = (lo - a.y) / dy;
                const double tb = (hi - a.y) / dy;
                const double x_lo = a.x + ta * (b.x - a.x);
                const double x_hi = a.x + tb * (b.x - a.x);
                xa = std::clamp(std::min(x_lo, x_hi) - margin, xmin, xmax);
                xb = std::clamp(std::max(x_lo, x_hi) + margin, xmin, xmax);
            }
            const int i0 = col(xa), i1 = col(xb);
            for (int i = i0; i <= i1; ++i) f(index(i, j));
        }
    }

  private:
    static int clamp_index(double v, int n) {
        if (!(v > 0)) return 0;  // also NaN
        if (v >= n - 1) return n - 1;
        return static_cast<int>(v);
    }

    double m_x0 = 0;
    double m_y0 = 0;
    double m_cell = 1;
    int m_nx = 1;
    int m_ny = 1;
};

Box bounds_of(const PlanarMap& map, double margin) {
    Box box;
    for (const Polyline& line : map.lines)
        for (const Point2& p : line) box.add(p);
    if (box.x0 <= box.x1) {
        box.x0 -= margin;
        box.y0 -= margin;
        box.x1 += margin;
        box.y1 += margin;
    }
    return box;
}

// The original (fisheye) lines, for the distortion term: a static grid whose cells list their
// segments sorted by line, so a query for one line reads only that line's segments.
class OriginalIndex {
  public:
    OriginalIndex(const PlanarMap& original, double cell)
        : m_lines(&original.lines), m_frame(bounds_of(original, cell), cell) {
        struct Item {
            std::size_t cell;
            std::uint32_t line;
            std::uint32_t seg;
        };
        std::vector<Item> items;
        for (std::uint32_t l = 0; l < original.lines.size(); ++l) {
            const Polyline& line = original.lines[l];
            for (std::uint32_t s = 0; s + 1 < line.size(); ++s)
                m_frame.for_each_cell_of_segment(line[s], line[s + 1], [&](std::size_t c) {
                    items.push_back({c, l, s});
                });
        }
        std::sort(items.begin(), items.end(), [](const Item& a, const Item& b) {
            if (a.cell != b.cell) return a.cell < b.cell;
            if (a.line != b.line) return a.line < b.line;
            return a.seg < b.seg;
        });
        m_start.assign(m_frame.cells() + 1, 0);
        for (const Item& it : items) ++m_start[it.cell + 1];
        for (std::size_t c = 0; c < m_frame.cells(); ++c) m_start[c + 1] += m_start[c];
        m_entries.reserve(items.size());
        for (const Item& it : items) m_entries.push_back({it.line, it.seg});
    }

    /// Squared distance from p to the original polyline of `line` (0 for an empty line).
    double distance2(std::uint32_t line, Point2 p) const {
        const Polyline& orig = (*m_lines)[line];
        if (orig.empty()) return 0;
        if (orig.size() == 1) return dist2(p, orig[0]);
        double best = std::numeric_limits<double>::infinity();
        const int ci = m_frame.col(p.x), cj = m_frame.row(p.y);
        const int rings = std::max(m_frame.nx(), m_frame.ny());
        for (int k = 0; k <= rings; ++k) {
            if (k > max_rings) {
                // Far from its original: scan the whole line rather than ever wider rings.
                for (std::size_t s = 0; s + 1 < orig.size(); ++s)
                    best = std::min(best, distance2_to_segment(p, orig[s], orig[s + 1]));
                return best;
            }
            visit_ring(ci, cj, k, [&](std::size_t c) { scan_cell(c, line, p, orig, best); });
            // Cells of ring k + 1 lie at least k cells away from p.
            const double reach = k * m_frame.cell();
            if (best <= reach * reach) return best;
        }
        return best;
    }

  private:
    struct Entry {
        std::uint32_t line;
        std::uint32_t seg;
    };

    template <class F>
    void visit_ring(int ci, int cj, int k, F&& f) const {
        const int nx = m_frame.nx(), ny = m_frame.ny();
        for (int j = cj - k; j <= cj + k; ++j) {
            if (j < 0 || j >= ny) continue;
            const bool edge_row = j == cj - k || j == cj + k;
            const int step = edge_row || k == 0 ? 1 : 2 * k;
            for (int i = ci - k; i <= ci + k; i += step)
                if (i >= 0 && i < nx) f(m_frame.index(i, j));
        }
    }

    void scan_cell(std::size_t c, std::uint32_t line, Point2 p, const Polyline& orig,
                   double& best) const {
        const Entry* begin = m_entries.data() + m_start[c];
        const Entry* end = m_entries.data() + m_start[c + 1];
        const Entry* it = std::lower_bound(
            begin, end, line, [](const Entry& e, std::uint32_t l) { return e.line < l; });
        for (; it != end && it->line == line; ++it)
            best = std::min(best, distance2_to_segment(p, orig[it->seg], orig[it->seg + 1]));
    }

    const std::vector<Polyline>* m_lines;
    GridFrame m_frame;
    std::vector<std::size_t> m_start;
    std::vector<Entry> m_entries;
};

double cell_size(const SmoothingParams& params) { return std::max(params.disc_radius_px, 1.0); }

// The energy of one interior vertex p between a and b: its share of ∫ w_c κ² ds, the squared
// turning angle over the mean length of its two segments, plus its share of ∫ w_d d² ds, the
// squared distance to the original line times that same length.
double vertex_energy(Point2 a, Point2 p, Point2 b, double d2, const SmoothingParams& params) {
    const Point2 e1 = sub(p, a);
    const Point2 e2 = sub(b, p);
    const double l1 = norm(e1);
    const double l2 = norm(e2);
    const double mean = (l1 + l2) / 2;
    double theta = 0;
    if (l1 > 0 && l2 > 0) theta = std::atan2(cross(e1, e2), e1.x * e2.x + e1.y * e2.y);
    return params.curvature_weight * theta * theta / std::max(mean, 1e-9) +
           params.distortion_weight * d2 * mean;
}

void check_params(const SmoothingParams& params) {
    if (!(params.gamma > 0 && params.gamma < 1))
        throw common::UsageError("line smoothing: gamma must lie in (0, 1)");
    if (!(params.disc_radius_px > 0) || !std::isfinite(params.disc_radius_px))
        throw common::UsageError("line smoothing: disc_radius_px must be positive");
    if (!(params.min_disc_radius_px > 0) || !std::isfinite(params.min_disc_radius_px))
        throw common::UsageError("line smoothing: min_disc_radius_px must be positive");
    if (!(params.curvature_weight >= 0) || !(params.distortion_weight >= 0))
        throw common::UsageError("line smoothing: the energy weights must be >= 0");
    if (params.max_iterations < 1)
        throw common::UsageError("line smoothing: max_iterations must be >= 1");
    if (!(params.min_relative_drop >= 0))
        throw common::UsageError("line smoothing: min_relative_drop must be >= 0");
}

// Signed area (shoelace, relative to c for precision) of the polygon closed by the chord
// from the last point back to the first.
double closed_area(const std::vector<Point2>& pts, Point2 c) {
    double twice = 0;
    for (std::size_t i = 0; i < pts.size(); ++i)
        twice += cross(sub(pts[i], c), sub(pts[(i + 1) % pts.size()], c));
    return twice / 2;
}

// The sampled cubic Bézier from p0 to p3 with unit tangents t0 (leaving p0) and t1 (arriving
// at p3) and handle lengths alpha and beta: n + 1 points at uniform parameters, the end points
// exact.
void sample_bezier(Point2 p0, Point2 p3, Point2 t0, Point2 t1, double alpha, double beta, int n,
                   std::vector<Point2>& out) {
    const Point2 p1{p0.x + alpha * t0.x, p0.y + alpha * t0.y};
    const Point2 p2{p3.x - beta * t1.x, p3.y - beta * t1.y};
    out.resize(static_cast<std::size_t>(n) + 1);
    out.front() = p0;
    for (int k = 1; k < n; ++k) {
        const double t = static_cast<double>(k) / n;
        const double u = 1 - t;
        const double b0 = u * u * u, b1 = 3 * u * u * t, b2 = 3 * u * t * t, b3 = t * t * t;
        out[k] = {b0 * p0.x + b1 * p1.x + b2 * p2.x + b3 * p3.x,
                  b0 * p0.y + b1 * p1.y + b2 * p2.y + b3 * p3.y};
    }
    out.back() = p3;
}

double max_segment(const std::vector<Point2>& pts) {
    double m = 0;
    for (std::size_t i = 0; i + 1 < pts.size(); ++i) m = std::max(m, dist(pts[i], pts[i + 1]));
    return m;
}

struct Segment {
    Point2 a;
    Point2 b;
};

class Smoother {
  public:
    Smoother(const PlanarMap& input, const SmoothingParams& params)
        : m_input(input),
          m_params(params),
          m_r(params.disc_radius_px),
          m_original(input, cell_size(params)),
          m_frame(bounds_of(input, 2 * params.disc_radius_px), params.disc_radius_px) {
        build_vertices();
        build_regions();
    }

    void run(SmoothingReport& report) {
        report.energy.push_back(total_energy());
        for (int pass = 1; pass <= m_params.max_iterations; ++pass) {
            m_pass = pass;
            for (std::uint32_t l = 0; l < m_first.size(); ++l) smooth_line(l);
            const double before = report.energy.back();
            const double after = total_energy();
            report.energy.push_back(after);
            report.iterations = pass;
            if (!(before - after > m_params.min_relative_drop * before)) {
                // Converged at this scale: go on with discs half as wide, if allowed.
                if (m_r / 2 < m_params.min_disc_radius_px) break;
                m_r /= 2;
                m_scale_start = pass;
            }
        }
        report.attempted = m_attempted;
        report.accepted = m_accepted;
    }

    PlanarMap result() const {
        PlanarMap out = m_input;
        for (std::uint32_t l = 0; l < m_first.size(); ++l) {
            Polyline& line = out.lines[l];
            line.clear();
            for (std::uint32_t v = m_first[l]; v != none; v = m_v[v].next) line.push_back(m_v[v].p);
        }
        return out;
    }

  private:
    struct Vertex {
        Point2 p;
        std::uint32_t prev = none;
        std::uint32_t next = none;
        std::uint32_t line = 0;
        double d2 = 0;  ///< squared distance to the original line
        int stamp = 0;  ///< the pass that last changed this vertex or its segments
        bool alive = true;
    };

    // A curve piece through the disc. A moving piece has vertices first..last inside the disc,
    // entered from `before` and left to `after` (both outside); a chord piece is one segment
    // before→after with both ends outside. `in` and `out` are where it crosses the circle.
    struct Piece {
        std::uint32_t line = 0;
        bool moving = false;
        std::uint32_t before = none, first = none, last = none, after = none;
        Point2 in, out;
        std::vector<Point2> inner_old;    ///< in, the inside vertices, out
        std::vector<std::uint32_t> segs;  ///< segment ids (start vertices) it covers
        double energy_old = 0;            ///< energy of before..after as they are
    };

    struct Candidate {
        std::vector<Point2> inner;  ///< in, samples, out
        std::vector<double> d2;
        double delta = 0;  ///< energy change of the line
    };

    // --- set-up ---------------------------------------------------------------------------

    void build_vertices() {
        const std::size_t n = m_input.lines.size();
        m_first.assign(n, none);
        m_segments.assign(m_frame.cells(), {});
        m_end_points.assign(m_frame.cells(), {});
        for (std::uint32_t l = 0; l < n; ++l) {
            const Polyline& line = m_input.lines[l];
            std::uint32_t prev = none;
            for (std::size_t i = 0; i < line.size(); ++i) {
                const std::uint32_t id = new_vertex(line[i], l, m_original.distance2(l, line[i]));
                link(prev, id);
                if (prev == none) m_first[l] = id;
                prev = id;
            }
            for (std::uint32_t v = m_first[l]; v != none && m_v[v].next != none; v = m_v[v].next)
                insert_segment(v);
            if (!line.empty()) {
                for (const Point2& e : {line.front(), line.back()})
                    m_end_points[m_frame.index(m_frame.col(e.x), m_frame.row(e.y))].push_back(e);
            }
        }
    }

    void build_regions() {
        m_line_regions.assign(m_input.lines.size(), {});
        for (std::uint32_t r = 0; r < m_input.regions.size(); ++r) {
            const Region& region = m_input.regions[r];
            m_area0.push_back(region_area(m_input, region));
            for (const LineRef& ref : region.boundary) {
                FOVEA_CHECK(ref.line < m_input.lines.size());
                auto& list = m_line_regions[ref.line];
                auto it = std::find_if(list.begin(), list.end(),
                                       [&](const auto& e) { return e.first == r; });
                if (it == list.end()) it = list.insert(list.end(), {r, 0});
                it->second += ref.reversed ? -1 : 1;
            }
        }
        m_area = m_area0;
    }

    std::uint32_t new_vertex(Point2 p, std::uint32_t line, double d2) {
        Vertex v;
        v.p = p;
        v.line = line;
        v.d2 = d2;
        v.stamp = m_pass;
        m_v.push_back(v);
        return static_cast<std::uint32_t>(m_v.size() - 1);
    }

    void link(std::uint32_t a, std::uint32_t b) {
        if (a != none) m_v[a].next = b;
        if (b != none) m_v[b].prev = a;
    }

    void insert_segment(std::uint32_t s) {
        m_frame.for_each_cell_of_segment(m_v[s].p, m_v[m_v[s].next].p,
                                         [&](std::size_t c) { m_segments[c].push_back(s); });
    }

    void erase_segment(std::uint32_t s) {
        m_frame.for_each_cell_of_segment(m_v[s].p, m_v[m_v[s].next].p, [&](std::size_t c) {
            auto& cell = m_segments[c];
            auto it = std::find(cell.begin(), cell.end(), s);
            if (it != cell.end()) {
                *it = cell.back();
                cell.pop_back();
            }
        });
    }

    // --- energy ---------------------------------------------------------------------------

    double line_energy(std::uint32_t l) const {
        double e = 0;
        for (std::uint32_t v = m_first[l]; v != none; v = m_v[v].next) {
            const Vertex& x = m_v[v];
            if (x.prev == none || x.next == none) continue;
            e += vertex_energy(m_v[x.prev].p, x.p, m_v[x.next].p, x.d2, m_params);
        }
        return e;
    }

    double total_energy() const {
        double e = 0;
        for (std::uint32_t l = 0; l < m_first.size(); ++l) e += line_energy(l);
        return e;
    }

    // Energy of the vertices `before`, mid..., `after` in the sequence
    // [prev(before)] before mid... after [next(after)]; an end of the line contributes nothing.
    double window_energy(const Piece& piece, const std::vector<Point2>& mid,
                         const std::vector<double>& mid_d2) const {
        const Vertex& b = m_v[piece.before];
        const Vertex& a = m_v[piece.after];
        double e = 0;
        if (b.prev != none)
            e += vertex_energy(m_v[b.prev].p, b.p, mid.empty() ? a.p : mid.front(), b.d2, m_params);
        for (std::size_t i = 0; i < mid.size(); ++i) {
            const Point2 prev = i == 0 ? b.p : mid[i - 1];
            const Point2 next = i + 1 == mid.size() ? a.p : mid[i + 1];
            e += vertex_energy(prev, mid[i], next, mid_d2[i], m_params);
        }
        if (a.next != none)
            e += vertex_energy(mid.empty() ? b.p : mid.back(), a.p, m_v[a.next].p, a.d2, m_params);
        return e;
    }

    // --- the pass -------------------------------------------------------------------------

    void smooth_line(std::uint32_t l) {
        // Disc centres at vertices about r apart by arc length, never at an end point.
        double s = (m_pass % 2 == 0) ? m_r / 2 : 0;
        std::uint32_t v = m_first[l];
        while (v != none && m_v[v].next != none) {
            const std::uint32_t next = m_v[v].next;
            s += dist(m_v[v].p, m_v[next].p);
            v = next;
            if (m_v[v].next == none) break;
            if (s >= m_r) {
                s = 0;
                v = try_disc(v);
            }
        }
    }

    // Solves the sub-problem in the disc centred at vertex `centre`; returns the vertex the
    // walk goes on from (the centre, or the end of the curve that replaced it).
    std::uint32_t try_disc(std::uint32_t centre) {
        const Point2 c = m_v[centre].p;
        if (end_point_near(c)) return centre;
        std::vector<Piece> pieces;
        if (!find_pieces(c, pieces)) return centre;
        if (!std::any_of(pieces.begin(), pieces.end(), [](const Piece& p) { return p.moving; }))
            return centre;
        if (!recently_changed(pieces)) return centre;
        if (pieces.size() == 2 && !pieces_compatible(pieces[0], pieces[1])) return centre;
        // The two pieces may meet at most once, properly (§4.3.2).
        int contacts_old = 0;
        bool proper_old = true;
        if (pieces.size() == 2) {
            contacts_old = count_contacts(pieces[0], pieces[0].inner_old, pieces[1],
                                          pieces[1].inner_old, proper_old);
            if (contacts_old > 1 || (contacts_old == 1 && !proper_old)) return centre;
        }

        std::vector<std::vector<Candidate>> candidates(pieces.size());
        for (std::size_t i = 0; i < pieces.size(); ++i)
            if (pieces[i].moving) make_candidates(c, pieces[i], candidates[i]);

        // Combinations in order of total energy change; index -1 leaves a piece as it is.
        struct Combination {
            double delta;
            int a;
            int b;
        };
        std::vector<Combination> combos;
        const int na = static_cast<int>(candidates[0].size());
        const int nb = pieces.size() == 2 ? static_cast<int>(candidates[1].size()) : 0;
        for (int i = -1; i < na; ++i)
            for (int j = -1; j < nb; ++j) {
                if (i < 0 && j < 0) continue;
                const double d =
                    (i >= 0 ? candidates[0][i].delta : 0) + (j >= 0 ? candidates[1][j].delta : 0);
                if (d < 0) combos.push_back({d, i, j});
            }
        std::stable_sort(
            combos.begin(), combos.end(),
            [](const Combination& x, const Combination& y) { return x.delta < y.delta; });
        if (combos.size() > max_combinations) combos.resize(max_combinations);

        for (const Combination& combo : combos) {
            ++m_attempted;
            const Candidate* chosen[2] = {combo.a >= 0 ? &candidates[0][combo.a] : nullptr,
                                          combo.b >= 0 ? &candidates[1][combo.b] : nullptr};
            if (!replacement_valid(c, pieces, chosen, contacts_old)) continue;
            ++m_accepted;
            std::uint32_t resume = centre;
            for (std::size_t i = 0; i < pieces.size(); ++i) {
                if (chosen[i] == nullptr) continue;
                const bool holds_centre =
                    m_v[centre].line == pieces[i].line && contains_vertex(pieces[i], centre);
                const std::uint32_t end = apply(c, pieces[i], *chosen[i]);
                if (holds_centre) resume = end;
            }
            return resume;
        }
        return centre;
    }

    bool end_point_near(Point2 c) const {
        const double reach = m_r + end_point_margin_px;
        bool near = false;
        m_frame.for_each_cell_of_box(c.x - reach, c.y - reach, c.x + reach, c.y + reach,
                                     [&](std::size_t cell) {
                                         for (const Point2& e : m_end_points[cell])
                                             if (dist2(e, c) <= reach * reach) near = true;
                                     });
        return near;
    }

    bool inside(Point2 p, Point2 c) const { return dist2(p, c) < m_r * m_r; }

    // Both parameters where the line through a and b meets the circle; false if it misses.
    bool circle_params(Point2 a, Point2 b, Point2 c, double& t0, double& t1) const {
        const Point2 d = sub(b, a);
        const Point2 f = sub(a, c);
        const double qa = d.x * d.x + d.y * d.y;
        const double qb = 2 * (f.x * d.x + f.y * d.y);
        const double qc = f.x * f.x + f.y * f.y - m_r * m_r;
        const double disc = qb * qb - 4 * qa * qc;
        if (qa == 0 || disc < 0) return false;
        const double root = std::sqrt(disc);
        // Numerically stable pair of roots.
        const double q = -0.5 * (qb + std::copysign(root, qb));
        double r0 = q / qa;
        double r1 = q != 0 ? qc / q : r0;
        if (r0 > r1) std::swap(r0, r1);
        t0 = r0;
        t1 = r1;
        return true;
    }

    static Point2 lerp(Point2 a, Point2 b, double t) {
        return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)};
    }

    // The pieces of all lines through the disc; false when the disc is not a sub-problem.
    bool find_pieces(Point2 c, std::vector<Piece>& pieces) const {
        std::vector<std::uint32_t> segs;
        m_frame.for_each_cell_of_box(c.x - m_r, c.y - m_r, c.x + m_r, c.y + m_r,
                                     [&](std::size_t cell) {
                                         for (std::uint32_t s : m_segments[cell]) segs.push_back(s);
                                     });
        std::sort(segs.begin(), segs.end());
        segs.erase(std::unique(segs.begin(), segs.end()), segs.end());
        std::vector<std::uint32_t> seen_first;  // first inside vertex of each moving piece
        for (std::uint32_t s : segs) {
            const Point2 a = m_v[s].p;
            const Point2 b = m_v[m_v[s].next].p;
            if (distance2_to_segment(c, a, b) > m_r * m_r) continue;
            const bool in_a = inside(a, c);
            const bool in_b = inside(b, c);
            Piece piece;
            piece.line = m_v[s].line;
            if (!in_a && !in_b) {
                double t0 = 0, t1 = 0;
                if (!circle_params(a, b, c, t0, t1)) return false;
                piece.before = s;
                piece.after = m_v[s].next;
                piece.in = lerp(a, b, std::clamp(t0, 0.0, 1.0));
                piece.out = lerp(a, b, std::clamp(t1, 0.0, 1.0));
                piece.inner_old = {piece.in, piece.out};
                piece.segs = {s};
            } else {
                std::uint32_t first = in_a ? s : m_v[s].next;
                if (std::find(seen_first.begin(), seen_first.end(), walk_to_first(first, c)) !=
                    seen_first.end())
                    continue;
                if (!build_moving_piece(first, c, piece)) return false;
                seen_first.push_back(piece.first);
            }
            pieces.push_back(std::move(piece));
            if (pieces.size() > 2) return false;
        }
        return true;
    }

    std::uint32_t walk_to_first(std::uint32_t v, Point2 c) const {
        std::size_t steps = 0;
        while (m_v[v].prev != none && inside(m_v[m_v[v].prev].p, c) && steps++ < max_piece_vertices)
            v = m_v[v].prev;
        return v;
    }

    bool build_moving_piece(std::uint32_t v, Point2 c, Piece& piece) const {
        piece.moving = true;
        piece.first = walk_to_first(v, c);
        piece.before = m_v[piece.first].prev;
        std::uint32_t last = piece.first;
        std::size_t count = 1;
        while (m_v[last].next != none && inside(m_v[m_v[last].next].p, c)) {
            last = m_v[last].next;
            if (++count > max_piece_vertices) return false;
        }
        piece.last = last;
        piece.after = m_v[last].next;
        // End points never lie in the disc, so the piece is entered and left from outside.
        if (piece.before == none || piece.after == none) return false;
        double t0 = 0, t1 = 0;
        const Point2 pb = m_v[piece.before].p, pf = m_v[piece.first].p;
        const Point2 pl = m_v[piece.last].p, pa = m_v[piece.after].p;
        if (!circle_params(pb, pf, c, t0, t1)) return false;
        piece.in = lerp(pb, pf, std::clamp(t0, 0.0, 1.0));
        if (!circle_params(pl, pa, c, t0, t1)) return false;
        piece.out = lerp(pl, pa, std::clamp(t1, 0.0, 1.0));
        if (dist(piece.in, pb) < min_outer_px || dist(piece.out, pa) < min_outer_px) return false;
        piece.inner_old.push_back(piece.in);
        piece.segs.push_back(piece.before);
        std::vector<Point2> mid;
        std::vector<double> mid_d2;
        for (std::uint32_t u = piece.first;; u = m_v[u].next) {
            piece.inner_old.push_back(m_v[u].p);
            piece.segs.push_back(u);
            mid.push_back(m_v[u].p);
            mid_d2.push_back(m_v[u].d2);
            if (u == piece.last) break;
        }
        piece.inner_old.push_back(piece.out);
        std::sort(piece.segs.begin(), piece.segs.end());
        piece.energy_old = window_energy(piece, mid, mid_d2);
        return true;
    }

    bool contains_vertex(const Piece& piece, std::uint32_t v) const {
        if (!piece.moving) return false;
        for (std::uint32_t u = piece.first;; u = m_v[u].next) {
            if (u == v) return true;
            if (u == piece.last) return false;
        }
    }

    // Passes after the second skip a disc whose pieces and their neighbours have not changed
    // for two passes (both disc offsets): the same sub-problem would be solved again.
    bool recently_changed(const std::vector<Piece>& pieces) const {
        // A new scale starts afresh: every disc is a new sub-problem for two passes.
        if (m_pass <= m_scale_start + 2) return true;
        const int since = m_pass - 2;
        auto fresh = [&](std::uint32_t v) { return v != none && m_v[v].stamp >= since; };
        for (const Piece& piece : pieces) {
            const std::uint32_t before = piece.before, after = piece.after;
            if (fresh(before) || fresh(after) || fresh(m_v[before].prev) || fresh(m_v[after].next))
                return true;
            if (piece.moving)
                for (std::uint32_t u = piece.first;; u = m_v[u].next) {
                    if (fresh(u)) return true;
                    if (u == piece.last) break;
                }
        }
        return false;
    }

    // Two moving pieces of one line whose energy windows share a vertex cannot be scored
    // apart.
    bool pieces_compatible(const Piece& a, const Piece& b) const {
        if (a.line != b.line || !a.moving || !b.moving) return true;
        auto window = [&](const Piece& p) {
            return std::array<std::uint32_t, 4>{m_v[p.before].prev, p.before, p.after,
                                                m_v[p.after].next};
        };
        const auto wa = window(a), wb = window(b);
        for (std::uint32_t x : wa)
            for (std::uint32_t y : wb)
                if (x != none && x == y) return false;
        return true;
    }

    // The vertex about r of arc from v, walking back (prev) or forward (next): the direction
    // from it follows the line's course rather than its last jag.
    Point2 course_point(std::uint32_t v, bool back) const {
        double s = 0;
        std::uint32_t u = v;
        while (s < m_r) {
            const std::uint32_t w = back ? m_v[u].prev : m_v[u].next;
            if (w == none) break;
            s += dist(m_v[u].p, m_v[w].p);
            u = w;
        }
        return m_v[u].p;
    }

    static bool unit(Point2 d, Point2& u) {
        const double n = norm(d);
        if (!(n > 1e-9)) return false;
        u = {d.x / n, d.y / n};
        return true;
    }

    // §4.3.3: cubic Bézier curves from `in` to `out` with the given tangent directions whose
    // handle lengths keep the area between curve and chord. The sampled polygon's area is
    // bilinear in the two handle lengths (each sample is affine in them and the α², β² terms
    // are cross products of parallel vectors), so for a fixed sample count it is solved
    // exactly: for a given α the area is affine in β; with α = β it is quadratic.
    void make_candidates(Point2 c, const Piece& piece, std::vector<Candidate>& result) const {
        const Point2 in = piece.in, out = piece.out;
        const double chord = dist(in, out);
        if (!(chord > 1e-6)) return;
        const double target = closed_area(piece.inner_old, c);
        const Point2 pb = m_v[piece.before].p, pa = m_v[piece.after].p;

        std::vector<std::pair<Point2, Point2>> tangents;
        Point2 g0, g1, s0, s1;
        // Tangent continuity with the line outside the disc.
        if (unit(sub(in, pb), g0) && unit(sub(pa, out), g1)) tangents.push_back({g0, g1});
        // The line's course about r outside the disc on either side.
        if (unit(sub(in, course_point(piece.before, true)), s0) &&
            unit(sub(course_point(piece.after, false), out), s1)) {
            const bool same = !tangents.empty() && s0.x * g0.x + s0.y * g0.y > 1 - 1e-9 &&
                              s1.x * g1.x + s1.y * g1.y > 1 - 1e-9;
            if (!same) tangents.push_back({s0, s1});
        }

        std::vector<Point2> pts;
        auto area = [&](Point2 t0, Point2 t1, double alpha, double beta, int n) {
            sample_bezier(in, out, t0, t1, alpha, beta, n, pts);
            return closed_area(pts, c);
        };
        const double max_handle = max_handle_fraction * chord;
        for (const auto& [t0, t1] : tangents) {
            for (int mode = -1; mode < static_cast<int>(handle_fractions.size()); ++mode) {
                int n = std::max(1, static_cast<int>(std::ceil(chord / max_segment_px)));
                double alpha = 0, beta = 0;
                bool ok = false;
                for (int attempt = 0; attempt < 4; ++attempt) {
                    ok = false;
                    if (mode < 0) {
                        // α = β = s: area(s) = f0 + b s + a s², fitted from three samples.
                        const double h = chord / 2;
                        const double f0 = area(t0, t1, 0, 0, n);
                        const double f1 = area(t0, t1, h, h, n);
                        const double f2 = area(t0, t1, 2 * h, 2 * h, n);
                        const double qa = (f2 - 2 * f1 + f0) / (2 * h * h);
                        const double qb = (f1 - f0) / h - qa * h;
                        const double qc = f0 - target;
                        double root = -1;
                        if (std::abs(qa) < 1e-12 * std::max(1.0, std::abs(qb))) {
                            if (qb != 0) root = -qc / qb;
                        } else {
                            const double disc = qb * qb - 4 * qa * qc;
                            if (disc >= 0) {
                                const double sq = std::sqrt(disc);
                                const double ra = (-qb - sq) / (2 * qa);
                                const double rb = (-qb + sq) / (2 * qa);
                                // The root closest to a third of the chord, the usual handle.
                                const double pref = chord / 3;
                                const bool a_ok = ra >= 0 && ra <= max_handle;
                                const bool b_ok = rb >= 0 && rb <= max_handle;
                                if (a_ok && b_ok)
                                    root = std::abs(ra - pref) <= std::abs(rb - pref) ? ra : rb;
                                else if (a_ok)
                                    root = ra;
                                else if (b_ok)
                                    root = rb;
                            }
                        }
                        if (root >= 0 && root <= max_handle) {
                            alpha = beta = root;
                            ok = true;
                        }
                    } else {
                        alpha = handle_fractions[mode] * chord;
                        const double a0 = area(t0, t1, alpha, 0, n);
                        const double a1 = area(t0, t1, alpha, 1, n);
                        const double slope = a1 - a0;
                        if (std::abs(slope) > 1e-12 * std::max(1.0, chord)) {
                            beta = (target - a0) / slope;
                            ok = beta >= 0 && beta <= max_handle;
                        }
                    }
                    if (!ok) break;
                    sample_bezier(in, out, t0, t1, alpha, beta, n, pts);
                    const double longest = max_segment(pts);
                    if (longest <= max_segment_px) break;
                    n = std::max(n + 1, static_cast<int>(std::ceil(n * longest / max_segment_px)));
                    ok = false;
                }
                if (!ok) continue;
                Candidate cand;
                cand.inner = pts;
                cand.d2.reserve(pts.size());
                for (const Point2& p : pts) cand.d2.push_back(m_original.distance2(piece.line, p));
                cand.delta = window_energy(piece, cand.inner, cand.d2) - piece.energy_old;
                // A drop lost in rounding is no drop.
                if (cand.delta < -1e-9 * std::max(piece.energy_old, 1e-9))
                    result.push_back(std::move(cand));
            }
        }
        std::stable_sort(result.begin(), result.end(),
                         [](const Candidate& a, const Candidate& b) { return a.delta < b.delta; });
    }

    // The piece as segments: outer in, the inner polyline, outer out (a chord piece's outer
    // segments are the parts of its segment outside the circle).
    std::vector<Segment> piece_segments(const Piece& piece, const std::vector<Point2>& inner,
                                        std::size_t& inner_begin, std::size_t& inner_end) const {
        std::vector<Segment> segs;
        segs.push_back({m_v[piece.before].p, piece.in});
        inner_begin = segs.size();
        for (std::size_t i = 0; i + 1 < inner.size(); ++i) segs.push_back({inner[i], inner[i + 1]});
        inner_end = segs.size();
        segs.push_back({piece.out, m_v[piece.after].p});
        return segs;
    }

    // Contacts between two pieces, both outer parts excluded together (they do not change).
    int count_contacts(const Piece& a, const std::vector<Point2>& inner_a, const Piece& b,
                       const std::vector<Point2>& inner_b, bool& all_proper) const {
        std::size_t ab = 0, ae = 0, bb = 0, be = 0;
        const std::vector<Segment> sa = piece_segments(a, inner_a, ab, ae);
        const std::vector<Segment> sb = piece_segments(b, inner_b, bb, be);
        int count = 0;
        all_proper = true;
        for (std::size_t i = 0; i < sa.size(); ++i) {
            const bool outer_i = i < ab || i >= ae;
            for (std::size_t j = 0; j < sb.size(); ++j) {
                const bool outer_j = j < bb || j >= be;
                if (outer_i && outer_j) continue;
                if (!segments_intersect(sa[i].a, sa[i].b, sb[j].a, sb[j].b)) continue;
                ++count;
                if (!segments_cross_properly(sa[i].a, sa[i].b, sb[j].a, sb[j].b))
                    all_proper = false;
                if (count > 2) return count;
            }
        }
        return count;
    }

    // The constraints of §4.3.2 for a combination of replacements.
    bool replacement_valid(Point2 c, const std::vector<Piece>& pieces,
                           const Candidate* const chosen[2], int contacts_old) const {
        std::vector<std::uint32_t> excluded;
        for (const Piece& p : pieces) excluded.insert(excluded.end(), p.segs.begin(), p.segs.end());
        std::sort(excluded.begin(), excluded.end());

        for (std::size_t i = 0; i < pieces.size(); ++i) {
            if (chosen[i] == nullptr) continue;
            if (!simple_piece(pieces[i], chosen[i]->inner)) return false;
            if (!clear_of_others(chosen[i]->inner, excluded)) return false;
        }
        if (pieces.size() == 2) {
            bool proper = true;
            const int contacts = count_contacts(
                pieces[0], chosen[0] ? chosen[0]->inner : pieces[0].inner_old, pieces[1],
                chosen[1] ? chosen[1]->inner : pieces[1].inner_old, proper);
            if (contacts != contacts_old || !proper) return false;
        }
        return areas_within_gamma(c, pieces, chosen);
    }

    // The new inner polyline touches neither itself (but at shared vertices) nor the outer
    // segments of its own piece.
    bool simple_piece(const Piece& piece, const std::vector<Point2>& inner) const {
        const std::size_t n = inner.size() - 1;  // segments
        const Point2 pb = m_v[piece.before].p, pa = m_v[piece.after].p;
        for (std::size_t i = 0; i < n; ++i) {
            const Point2 a = inner[i], b = inner[i + 1];
            // Outer segments: adjacent to the first and the last inner segment.
            if (i == 0 ? adjacent_segments_overlap(a, b, pb)
                       : segments_intersect(a, b, pb, piece.in))
                return false;
            if (i + 1 == n ? adjacent_segments_overlap(b, a, pa)
                           : segments_intersect(a, b, piece.out, pa))
                return false;
            if (i + 1 < n && adjacent_segments_overlap(b, a, inner[i + 2])) return false;
            for (std::size_t j = i + 2; j < n; ++j)
                if (segments_intersect(a, b, inner[j], inner[j + 1])) return false;
        }
        return true;
    }

    // No new inner segment meets any segment of the map outside the disc's pieces.
    bool clear_of_others(const std::vector<Point2>& inner,
                         const std::vector<std::uint32_t>& excluded) const {
        for (std::size_t i = 0; i + 1 < inner.size(); ++i) {
            const Point2 a = inner[i], b = inner[i + 1];
            bool hit = false;
            m_frame.for_each_cell_of_segment(a, b, [&](std::size_t cell) {
                if (hit) return;
                for (std::uint32_t s : m_segments[cell]) {
                    if (std::binary_search(excluded.begin(), excluded.end(), s)) continue;
                    if (segments_intersect(a, b, m_v[s].p, m_v[m_v[s].next].p)) {
                        hit = true;
                        return;
                    }
                }
            });
            if (hit) return false;
        }
        return true;
    }

    // Change of a line's shoelace contribution when the chain before..after is replaced.
    double contribution_change(Point2 c, const Piece& piece,
                               const std::vector<Point2>& inner) const {
        const Point2 pb = sub(m_v[piece.before].p, c), pa = sub(m_v[piece.after].p, c);
        double old_sum = 0;
        Point2 prev = pb;
        for (std::uint32_t u = piece.first;; u = m_v[u].next) {
            const Point2 p = sub(m_v[u].p, c);
            old_sum += cross(prev, p);
            prev = p;
            if (u == piece.last) break;
        }
        old_sum += cross(prev, pa);
        double new_sum = 0;
        prev = pb;
        for (const Point2& q : inner) {
            const Point2 p = sub(q, c);
            new_sum += cross(prev, p);
            prev = p;
        }
        new_sum += cross(prev, pa);
        return (new_sum - old_sum) / 2;
    }

    bool areas_within_gamma(Point2 c, const std::vector<Piece>& pieces,
                            const Candidate* const chosen[2]) const {
        std::vector<std::pair<std::uint32_t, double>> deltas;  // region, change
        for (std::size_t i = 0; i < pieces.size(); ++i) {
            if (chosen[i] == nullptr) continue;
            const double change = contribution_change(c, pieces[i], chosen[i]->inner);
            for (const auto& [region, coef] : m_line_regions[pieces[i].line]) {
                const std::uint32_t r = region;  // a binding cannot be captured in clang 14
                auto it = std::find_if(deltas.begin(), deltas.end(),
                                       [&](const auto& d) { return d.first == r; });
                if (it == deltas.end()) it = deltas.insert(deltas.end(), {region, 0.0});
                it->second += coef * change;
            }
        }
        // A hair inside γ, so that recomputing the areas from scratch stays within it.
        const double limit = m_params.gamma * (1 - 1e-6);
        for (const auto& [region, change] : deltas)
            if (std::abs(m_area[region] + change - m_area0[region]) >
                limit * std::abs(m_area0[region]))
                return false;
        return true;
    }

    // Splices the candidate in place of the piece's inside vertices; returns the new vertex
    // on the circle where the piece leaves the disc.
    std::uint32_t apply(Point2 c, const Piece& piece, const Candidate& cand) {
        const double change = contribution_change(c, piece, cand.inner);
        for (const auto& [region, coef] : m_line_regions[piece.line])
            m_area[region] += coef * change;
        for (std::uint32_t s : piece.segs) erase_segment(s);
        for (std::uint32_t u = piece.first;; u = m_v[u].next) {
            m_v[u].alive = false;
            if (u == piece.last) break;
        }
        std::uint32_t prev = piece.before;
        for (std::size_t i = 0; i < cand.inner.size(); ++i) {
            const std::uint32_t id = new_vertex(cand.inner[i], piece.line, cand.d2[i]);
            link(prev, id);
            insert_segment(prev);
            prev = id;
        }
        link(prev, piece.after);
        insert_segment(prev);
        m_v[piece.before].stamp = m_pass;
        m_v[piece.after].stamp = m_pass;
        return prev;
    }

    const PlanarMap& m_input;
    SmoothingParams m_params;
    double m_r;
    OriginalIndex m_original;
    GridFrame m_frame;
    std::vector<Vertex> m_v;
    std::vector<std::uint32_t> m_first;
    std::vector<std::vector<std::uint32_t>> m_segments;  ///< per cell: segment start vertices
    std::vector<std::vector<Point2>> m_end_points;       ///< per cell: line end points
    std::vector<std::vector<std::pair<std::uint32_t, int>>> m_line_regions;
    std::vector<double> m_area0;
    std::vector<double> m_area;
    int m_pass = 0;
    int m_scale_start = 0;  // the pass after which the current disc radius began
    std::uint64_t m_attempted = 0;
    std::uint64_t m_accepted = 0;
};

std::size_t vertex_count(const PlanarMap& map) {
    std::size_t n = 0;
    for (const Polyline& line : map.lines) n += line.size();
    return n;
}

}  // namespace

double smoothing_energy(const PlanarMap& map, const PlanarMap& original,
                        const SmoothingParams& params) {
    check_params(params);
    FOVEA_CHECK(map.lines.size() == original.lines.size());
    const OriginalIndex index(original, cell_size(params));
    double e = 0;
    for (std::uint32_t l = 0; l < map.lines.size(); ++l) {
        const Polyline& line = map.lines[l];
        double line_e = 0;
        for (std::size_t i = 1; i + 1 < line.size(); ++i)
            line_e += vertex_energy(line[i - 1], line[i], line[i + 1], index.distance2(l, line[i]),
                                    params);
        e += line_e;
    }
    return e;
}

PlanarMap smooth_lines(const PlanarMap& input, const SmoothingParams& params,
                       SmoothingReport* report) {
    check_params(params);
    SmoothingReport local;
    SmoothingReport& rep = report != nullptr ? *report : local;
    rep = SmoothingReport{};
    rep.vertices_before = vertex_count(input);
    Smoother smoother(input, params);
    smoother.run(rep);
    PlanarMap out = smoother.result();
    rep.vertices_after = vertex_count(out);
    for (const Region& region : input.regions) {
        const double a0 = region_area(input, region);
        if (a0 == 0) continue;
        rep.worst_area_change =
            std::max(rep.worst_area_change, std::abs(region_area(out, region) - a0) / std::abs(a0));
    }
    return out;
}

}  // namespace fovea::client::map
