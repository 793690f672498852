// One disc sub-problem of the line smoothing: see disc_problem.hpp (thesis §4.3.2–4.3.4).

#include "client/map/smoothing/disc_problem.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "client/map/geometry.hpp"
#include "client/map/smoothing/bezier_fit.hpp"

namespace fovea::client::map::smoothing {
namespace {

double cross(Point2 a, Point2 b) { return a.x * b.y - a.y * b.x; }
Point2 sub(Point2 a, Point2 b) { return {a.x - b.x, a.y - b.y}; }
double norm(Point2 a) { return std::hypot(a.x, a.y); }
double dist(Point2 a, Point2 b) { return norm(sub(a, b)); }
double dist2(Point2 a, Point2 b) {
    const Point2 d = sub(a, b);
    return d.x * d.x + d.y * d.y;
}
Point2 lerp(Point2 a, Point2 b, double t) { return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)}; }

bool unit(Point2 d, Point2& u) {
    const double n = norm(d);
    if (!(n > 1e-9)) return false;
    u = {d.x / n, d.y / n};
    return true;
}

struct Segment {
    Point2 a;
    Point2 b;
};

// The piece as segments: outer in, the inner polyline, outer out (a chord piece's outer
// segments are the parts of its segment outside the circle).
std::vector<Segment> piece_segments(const LineNetwork& net, const Piece& piece,
                                    const std::vector<Point2>& inner, std::size_t& inner_begin,
                                    std::size_t& inner_end) {
    std::vector<Segment> segs;
    segs.push_back({net.vertex(piece.before).p, piece.in});
    inner_begin = segs.size();
    for (std::size_t i = 0; i + 1 < inner.size(); ++i) segs.push_back({inner[i], inner[i + 1]});
    inner_end = segs.size();
    segs.push_back({piece.out, net.vertex(piece.after).p});
    return segs;
}

}  // namespace

DiscProblem::DiscProblem(const LineNetwork& network, const OriginalIndex& original,
                         const SmoothingParams& params, Point2 centre, double r_px)
    : m_net(network), m_original(original), m_params(params), m_c(centre), m_r(r_px) {}

bool DiscProblem::inside(Point2 p) const { return dist2(p, m_c) < m_r * m_r; }

// Both parameters where the line through a and b meets the circle; false if it misses.
bool DiscProblem::circle_params(Point2 a, Point2 b, double& t0, double& t1) const {
    const Point2 d = sub(b, a);
    const Point2 f = sub(a, m_c);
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

bool DiscProblem::find_pieces() {
    m_pieces.clear();
    const Point2 c = m_c;
    const std::vector<std::uint32_t> segs =
        m_net.segments().ids_in_box(c.x - m_r, c.y - m_r, c.x + m_r, c.y + m_r);
    std::vector<std::uint32_t> seen_first;  // first inside vertex of each moving piece
    for (std::uint32_t s : segs) {
        const Vertex& vs = m_net.vertex(s);
        const Point2 a = vs.p;
        const Point2 b = m_net.vertex(vs.next).p;
        if (distance2_to_segment(c, a, b) > m_r * m_r) continue;
        const bool in_a = inside(a);
        const bool in_b = inside(b);
        Piece piece;
        piece.line = vs.line;
        if (!in_a && !in_b) {
            double t0 = 0, t1 = 0;
            if (!circle_params(a, b, t0, t1)) return false;
            piece.before = s;
            piece.after = vs.next;
            piece.in = lerp(a, b, std::clamp(t0, 0.0, 1.0));
            piece.out = lerp(a, b, std::clamp(t1, 0.0, 1.0));
            piece.inner_old = {piece.in, piece.out};
            piece.segs = {s};
        } else {
            std::uint32_t first = in_a ? s : vs.next;
            if (std::find(seen_first.begin(), seen_first.end(), walk_to_first(first)) !=
                seen_first.end())
                continue;
            if (!build_moving_piece(first, piece)) return false;
            seen_first.push_back(piece.first);
        }
        m_pieces.push_back(std::move(piece));
        if (m_pieces.size() > 2) return false;
    }
    return true;
}

std::uint32_t DiscProblem::walk_to_first(std::uint32_t v) const {
    std::size_t steps = 0;
    while (m_net.vertex(v).prev != none && inside(m_net.vertex(m_net.vertex(v).prev).p) &&
           steps++ < max_piece_vertices)
        v = m_net.vertex(v).prev;
    return v;
}

bool DiscProblem::build_moving_piece(std::uint32_t v, Piece& piece) const {
    piece.moving = true;
    piece.first = walk_to_first(v);
    piece.before = m_net.vertex(piece.first).prev;
    std::uint32_t last = piece.first;
    std::size_t count = 1;
    while (m_net.vertex(last).next != none && inside(m_net.vertex(m_net.vertex(last).next).p)) {
        last = m_net.vertex(last).next;
        if (++count > max_piece_vertices) return false;
    }
    piece.last = last;
    piece.after = m_net.vertex(last).next;
    // End points never lie in the disc, so the piece is entered and left from outside.
    if (piece.before == none || piece.after == none) return false;
    double t0 = 0, t1 = 0;
    const Point2 pb = m_net.vertex(piece.before).p, pf = m_net.vertex(piece.first).p;
    const Point2 pl = m_net.vertex(piece.last).p, pa = m_net.vertex(piece.after).p;
    if (!circle_params(pb, pf, t0, t1)) return false;
    piece.in = lerp(pb, pf, std::clamp(t0, 0.0, 1.0));
    if (!circle_params(pl, pa, t0, t1)) return false;
    piece.out = lerp(pl, pa, std::clamp(t1, 0.0, 1.0));
    if (dist(piece.in, pb) < min_outer_px || dist(piece.out, pa) < min_outer_px) return false;
    piece.inner_old.push_back(piece.in);
    piece.segs.push_back(piece.before);
    std::vector<Point2> mid;
    std::vector<double> mid_d2;
    for (std::uint32_t u = piece.first;; u = m_net.vertex(u).next) {
        piece.inner_old.push_back(m_net.vertex(u).p);
        piece.segs.push_back(u);
        mid.push_back(m_net.vertex(u).p);
        mid_d2.push_back(m_net.vertex(u).d2);
        if (u == piece.last) break;
    }
    piece.inner_old.push_back(piece.out);
    std::sort(piece.segs.begin(), piece.segs.end());
    piece.energy_old = window_energy(piece, mid, mid_d2);
    return true;
}

bool DiscProblem::has_moving_piece() const {
    return std::any_of(m_pieces.begin(), m_pieces.end(), [](const Piece& p) { return p.moving; });
}

bool DiscProblem::pieces_compatible() const {
    if (m_pieces.size() != 2) return true;
    const Piece& a = m_pieces[0];
    const Piece& b = m_pieces[1];
    if (a.line != b.line || !a.moving || !b.moving) return true;
    auto window = [&](const Piece& p) {
        return std::array<std::uint32_t, 4>{m_net.vertex(p.before).prev, p.before, p.after,
                                            m_net.vertex(p.after).next};
    };
    const auto wa = window(a), wb = window(b);
    for (std::uint32_t x : wa)
        for (std::uint32_t y : wb)
            if (x != none && x == y) return false;
    return true;
}

bool DiscProblem::contacts_allowed() {
    m_contacts_old = 0;
    if (m_pieces.size() != 2) return true;
    bool proper_old = true;
    m_contacts_old = count_contacts(m_pieces[0].inner_old, m_pieces[1].inner_old, proper_old);
    return !(m_contacts_old > 1 || (m_contacts_old == 1 && !proper_old));
}

// Energy of the vertices `before`, mid..., `after` in the sequence
// [prev(before)] before mid... after [next(after)]; an end of the line contributes nothing.
double DiscProblem::window_energy(const Piece& piece, const std::vector<Point2>& mid,
                                  const std::vector<double>& mid_d2) const {
    const Vertex& b = m_net.vertex(piece.before);
    const Vertex& a = m_net.vertex(piece.after);
    double e = 0;
    if (b.prev != none)
        e += vertex_energy(m_net.vertex(b.prev).p, b.p, mid.empty() ? a.p : mid.front(), b.d2,
                           m_params);
    for (std::size_t i = 0; i < mid.size(); ++i) {
        const Point2 prev = i == 0 ? b.p : mid[i - 1];
        const Point2 next = i + 1 == mid.size() ? a.p : mid[i + 1];
        e += vertex_energy(prev, mid[i], next, mid_d2[i], m_params);
    }
    if (a.next != none)
        e += vertex_energy(mid.empty() ? b.p : mid.back(), a.p, m_net.vertex(a.next).p, a.d2,
                           m_params);
    return e;
}

// The vertex about r of arc from v, walking back (prev) or forward (next): the direction
// from it follows the line's course rather than its last jag.
Point2 DiscProblem::course_point(std::uint32_t v, bool back) const {
    double s = 0;
    std::uint32_t u = v;
    while (s < m_r) {
        const std::uint32_t w = back ? m_net.vertex(u).prev : m_net.vertex(u).next;
        if (w == none) break;
        s += dist(m_net.vertex(u).p, m_net.vertex(w).p);
        u = w;
    }
    return m_net.vertex(u).p;
}

void DiscProblem::make_candidates() {
    m_candidates.assign(m_pieces.size(), {});
    for (std::size_t i = 0; i < m_pieces.size(); ++i)
        if (m_pieces[i].moving) make_candidates(m_pieces[i], m_candidates[i]);
}

// §4.3.3: for each pair of tangent directions and each handle mode, the Bézier curve that
// keeps the area between curve and chord; a candidate only if it lowers the line's energy.
void DiscProblem::make_candidates(const Piece& piece, std::vector<Candidate>& result) const {
    const Point2 c = m_c;
    const Point2 in = piece.in, out = piece.out;
    const double chord = dist(in, out);
    if (!(chord > 1e-6)) return;
    const double target = closed_area(piece.inner_old, c);
    const Point2 pb = m_net.vertex(piece.before).p, pa = m_net.vertex(piece.after).p;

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
    for (const auto& [t0, t1] : tangents) {
        for (int mode = first_handle_mode; mode < handle_mode_end; ++mode) {
            if (!fit_bezier(in, out, t0, t1, mode, target, c, pts)) continue;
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

std::vector<Combination> DiscProblem::combinations() const {
    // Index −1 leaves a piece as it is.
    std::vector<Combination> combos;
    const int na = static_cast<int>(m_candidates[0].size());
    const int nb = m_pieces.size() == 2 ? static_cast<int>(m_candidates[1].size()) : 0;
    for (int i = -1; i < na; ++i)
        for (int j = -1; j < nb; ++j) {
            if (i < 0 && j < 0) continue;
            const double d =
                (i >= 0 ? m_candidates[0][i].delta : 0) + (j >= 0 ? m_candidates[1][j].delta : 0);
            if (d < 0) combos.push_back({d, i, j});
        }
    std::stable_sort(combos.begin(), combos.end(),
                     [](const Combination& x, const Combination& y) { return x.delta < y.delta; });
    if (combos.size() > max_combinations) combos.resize(max_combinations);
    return combos;
}

// Contacts between the two pieces, both outer parts excluded together (they do not change).
int DiscProblem::count_contacts(const std::vector<Point2>& inner_a,
                                const std::vector<Point2>& inner_b, bool& all_proper) const {
    std::size_t ab = 0, ae = 0, bb = 0, be = 0;
    const std::vector<Segment> sa = piece_segments(m_net, m_pieces[0], inner_a, ab, ae);
    const std::vector<Segment> sb = piece_segments(m_net, m_pieces[1], inner_b, bb, be);
    int count = 0;
    all_proper = true;
    for (std::size_t i = 0; i < sa.size(); ++i) {
        const bool outer_i = i < ab || i >= ae;
        for (std::size_t j = 0; j < sb.size(); ++j) {
            const bool outer_j = j < bb || j >= be;
            if (outer_i && outer_j) continue;
            if (!segments_intersect(sa[i].a, sa[i].b, sb[j].a, sb[j].b)) continue;
            ++count;
            if (!segments_cross_properly(sa[i].a, sa[i].b, sb[j].a, sb[j].b)) all_proper = false;
            if (count > 2) return count;
        }
    }
    return count;
}

bool DiscProblem::valid(const Combination& combo) const {
    const Candidate* const chosen[2] = {combo.a >= 0 ? &m_candidates[0][combo.a] : nullptr,
                                        combo.b >= 0 ? &m_candidates[1][combo.b] : nullptr};
    std::vector<std::uint32_t> excluded;
    for (const Piece& p : m_pieces) excluded.insert(excluded.end(), p.segs.begin(), p.segs.end());
    std::sort(excluded.begin(), excluded.end());

    for (std::size_t i = 0; i < m_pieces.size(); ++i) {
        if (chosen[i] == nullptr) continue;
        if (!simple_piece(m_pieces[i], chosen[i]->inner)) return false;
        if (!clear_of_others(chosen[i]->inner, excluded)) return false;
    }
    if (m_pieces.size() == 2) {
        bool proper = true;
        const int contacts =
            count_contacts(chosen[0] ? chosen[0]->inner : m_pieces[0].inner_old,
                           chosen[1] ? chosen[1]->inner : m_pieces[1].inner_old, proper);
        if (contacts != m_contacts_old || !proper) return false;
    }
    return areas_within_gamma(chosen);
}

// The new inner polyline touches neither itself (but at shared vertices) nor the outer
// segments of its own piece.
bool DiscProblem::simple_piece(const Piece& piece, const std::vector<Point2>& inner) const {
    const std::size_t n = inner.size() - 1;  // segments
    const Point2 pb = m_net.vertex(piece.before).p, pa = m_net.vertex(piece.after).p;
    for (std::size_t i = 0; i < n; ++i) {
        const Point2 a = inner[i], b = inner[i + 1];
        // Outer segments: adjacent to the first and the last inner segment.
        if (i == 0 ? adjacent_segments_overlap(a, b, pb) : segments_intersect(a, b, pb, piece.in))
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
bool DiscProblem::clear_of_others(const std::vector<Point2>& inner,
                                  const std::vector<std::uint32_t>& excluded) const {
    for (std::size_t i = 0; i + 1 < inner.size(); ++i) {
        const Point2 a = inner[i], b = inner[i + 1];
        bool hit = false;
        m_net.segments().for_each_near_segment(a, b, [&](std::uint32_t s) {
            if (hit || std::binary_search(excluded.begin(), excluded.end(), s)) return;
            const Vertex& v = m_net.vertex(s);
            if (segments_intersect(a, b, v.p, m_net.vertex(v.next).p)) hit = true;
        });
        if (hit) return false;
    }
    return true;
}

bool DiscProblem::areas_within_gamma(const Candidate* const chosen[2]) const {
    std::vector<std::pair<std::uint32_t, double>> deltas;  // region, change
    for (std::size_t i = 0; i < m_pieces.size(); ++i) {
        if (chosen[i] == nullptr) continue;
        const double change = contribution_change(m_net, m_c, m_pieces[i], chosen[i]->inner);
        for (const auto& [region, coef] : m_net.line_regions(m_pieces[i].line)) {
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
        if (std::abs(m_net.area(region) + change - m_net.area0(region)) >
            limit * std::abs(m_net.area0(region)))
            return false;
    return true;
}

double contribution_change(const LineNetwork& net, Point2 c, const Piece& piece,
                           const std::vector<Point2>& inner) {
    const Point2 pb = sub(net.vertex(piece.before).p, c), pa = sub(net.vertex(piece.after).p, c);
    double old_sum = 0;
    Point2 prev = pb;
    for (std::uint32_t u = piece.first;; u = net.vertex(u).next) {
        const Point2 p = sub(net.vertex(u).p, c);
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

std::uint32_t apply_replacement(LineNetwork& net, Point2 c, const Piece& piece,
                                const Candidate& cand, int pass) {
    net.add_line_area_change(piece.line, contribution_change(net, c, piece, cand.inner));
    for (std::uint32_t s : piece.segs) net.erase_segment(s);
    for (std::uint32_t u = piece.first;; u = net.vertex(u).next) {
        net.vertex(u).alive = false;
        if (u == piece.last) break;
    }
    std::uint32_t prev = piece.before;
    for (std::size_t i = 0; i < cand.inner.size(); ++i) {
        const std::uint32_t id = net.new_vertex(cand.inner[i], piece.line, cand.d2[i], pass);
        net.link(prev, id);
        net.insert_segment(prev);
        prev = id;
    }
    net.link(prev, piece.after);
    net.insert_segment(prev);
    net.vertex(piece.before).stamp = pass;
    net.vertex(piece.after).stamp = pass;
    return prev;
}

bool piece_contains(const LineNetwork& net, const Piece& piece, std::uint32_t v) {
    if (!piece.moving) return false;
    for (std::uint32_t u = piece.first;; u = net.vertex(u).next) {
        if (u == v) return true;
        if (u == piece.last) return false;
    }
}

}  // namespace fovea::client::map::smoothing
