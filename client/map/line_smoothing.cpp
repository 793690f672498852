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
// The pieces live in client/map/smoothing/: segment_grid (the uniform grids), original_index
// (distance to the original lines), line_network (the editable chains, region areas, vertex
// energy), bezier_fit (the area-preserving curve), disc_problem (one sub-problem: its pieces,
// candidates and constraints). This file is the pass driver: where discs go, when a scale
// ends, and the public API.
//
// Everything runs in one thread in a fixed order (lines by index, vertices along the line),
// and every container that is iterated is ordered, so the output depends only on the input.

#include "client/map/line_smoothing.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "client/map/smoothing/disc_problem.hpp"
#include "client/map/smoothing/line_network.hpp"
#include "client/map/smoothing/original_index.hpp"
#include "common/util/errors.hpp"

namespace fovea::client::map {
namespace {

using smoothing::DiscProblem;
using smoothing::LineNetwork;
using smoothing::none;
using smoothing::OriginalIndex;

/// A disc is skipped when a line end point lies within r plus this margin of its centre.
constexpr double end_point_margin_px = 1e-2;

double cell_size(const SmoothingParams& params) { return std::max(params.disc_radius_px, 1.0); }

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

class Smoother {
  public:
    Smoother(const PlanarMap& input, const SmoothingParams& params)
        : m_params(params),
          m_r(params.disc_radius_px),
          m_original(input, cell_size(params)),
          m_net(input, m_original, params.disc_radius_px) {}

    void run(SmoothingReport& report) {
        report.energy.push_back(total_energy());
        for (int pass = 1; pass <= m_params.max_iterations; ++pass) {
            m_pass = pass;
            for (std::uint32_t l = 0; l < m_net.line_count(); ++l) smooth_line(l);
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

    PlanarMap result() const { return m_net.to_map(); }

  private:
    double total_energy() const {
        double e = 0;
        for (std::uint32_t l = 0; l < m_net.line_count(); ++l) e += m_net.line_energy(l, m_params);
        return e;
    }

    double dist(std::uint32_t a, std::uint32_t b) const {
        const Point2 p = m_net.vertex(a).p, q = m_net.vertex(b).p;
        return std::hypot(p.x - q.x, p.y - q.y);
    }

    void smooth_line(std::uint32_t l) {
        // Disc centres at vertices about r apart by arc length, never at an end point.
        double s = (m_pass % 2 == 0) ? m_r / 2 : 0;
        std::uint32_t v = m_net.first(l);
        while (v != none && m_net.vertex(v).next != none) {
            const std::uint32_t next = m_net.vertex(v).next;
            s += dist(v, next);
            v = next;
            if (m_net.vertex(v).next == none) break;
            if (s >= m_r) {
                s = 0;
                v = try_disc(v);
            }
        }
    }

    // Solves the sub-problem in the disc centred at vertex `centre`; returns the vertex the
    // walk goes on from (the centre, or the end of the curve that replaced it).
    std::uint32_t try_disc(std::uint32_t centre) {
        const Point2 c = m_net.vertex(centre).p;
        if (m_net.end_point_near(c, m_r + end_point_margin_px)) return centre;
        DiscProblem disc(m_net, m_original, m_params, c, m_r);
        if (!disc.find_pieces()) return centre;
        if (!disc.has_moving_piece()) return centre;
        if (!recently_changed(disc.pieces())) return centre;
        if (!disc.pieces_compatible()) return centre;
        if (!disc.contacts_allowed()) return centre;
        disc.make_candidates();
        for (const smoothing::Combination& combo : disc.combinations()) {
            ++m_attempted;
            if (!disc.valid(combo)) continue;
            ++m_accepted;
            std::uint32_t resume = centre;
            const int chosen[2] = {combo.a, combo.b};
            for (std::size_t i = 0; i < disc.pieces().size(); ++i) {
                if (chosen[i] < 0) continue;
                const smoothing::Piece& piece = disc.pieces()[i];
                const bool holds_centre = m_net.vertex(centre).line == piece.line &&
                                          smoothing::piece_contains(m_net, piece, centre);
                const std::uint32_t end = smoothing::apply_replacement(
                    m_net, c, piece, disc.candidates(i)[chosen[i]], m_pass);
                if (holds_centre) resume = end;
            }
            return resume;
        }
        return centre;
    }

    // Passes after the second skip a disc whose pieces and their neighbours have not changed
    // for two passes (both disc offsets): the same sub-problem would be solved again.
    bool recently_changed(const std::vector<smoothing::Piece>& pieces) const {
        // A new scale starts afresh: every disc is a new sub-problem for two passes.
        if (m_pass <= m_scale_start + 2) return true;
        const int since = m_pass - 2;
        auto fresh = [&](std::uint32_t v) { return v != none && m_net.vertex(v).stamp >= since; };
        for (const smoothing::Piece& piece : pieces) {
            const std::uint32_t before = piece.before, after = piece.after;
            if (fresh(before) || fresh(after) || fresh(m_net.vertex(before).prev) ||
                fresh(m_net.vertex(after).next))
                return true;
            if (piece.moving)
                for (std::uint32_t u = piece.first;; u = m_net.vertex(u).next) {
                    if (fresh(u)) return true;
                    if (u == piece.last) break;
                }
        }
        return false;
    }

    SmoothingParams m_params;
    double m_r;
    OriginalIndex m_original;
    LineNetwork m_net;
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
            line_e += smoothing::vertex_energy(line[i - 1], line[i], line[i + 1],
                                               index.distance2(l, line[i]), params);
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
