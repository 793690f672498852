#include "tests/support/geos_judge.hpp"

#include <geos_c.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace fovea::test {

using client::map::LineRef;
using client::map::Point2;

namespace {

class Geos {
  public:
    Geos() : m_ctx(GEOS_init_r()) {}  // GEOS 3.11: GEOSContext_new came later
    ~Geos() { GEOS_finish_r(m_ctx); }
    Geos(const Geos&) = delete;
    Geos& operator=(const Geos&) = delete;

    GEOSContextHandle_t ctx() const { return m_ctx; }

    GEOSGeometry* line(const Polyline& pts) const {
        GEOSCoordSequence* seq = GEOSCoordSeq_create_r(m_ctx, pts.size(), 2);
        for (std::size_t i = 0; i < pts.size(); ++i)
            GEOSCoordSeq_setXY_r(m_ctx, seq, i, pts[i].x, pts[i].y);
        return GEOSGeom_createLineString_r(m_ctx, seq);
    }

    double polygon_area(const Polyline& ring) const {
        GEOSCoordSequence* seq = GEOSCoordSeq_create_r(m_ctx, ring.size(), 2);
        for (std::size_t i = 0; i < ring.size(); ++i)
            GEOSCoordSeq_setXY_r(m_ctx, seq, i, ring[i].x, ring[i].y);
        GEOSGeometry* shell = GEOSGeom_createLinearRing_r(m_ctx, seq);
        GEOSGeometry* poly = GEOSGeom_createPolygon_r(m_ctx, shell, nullptr, 0);
        double area = 0;
        GEOSArea_r(m_ctx, poly, &area);
        GEOSGeom_destroy_r(m_ctx, poly);
        return area;
    }

    bool polygon_contains(const Polyline& ring, double x, double y) const {
        GEOSCoordSequence* seq = GEOSCoordSeq_create_r(m_ctx, ring.size(), 2);
        for (std::size_t i = 0; i < ring.size(); ++i)
            GEOSCoordSeq_setXY_r(m_ctx, seq, i, ring[i].x, ring[i].y);
        GEOSGeometry* shell = GEOSGeom_createLinearRing_r(m_ctx, seq);
        GEOSGeometry* poly = GEOSGeom_createPolygon_r(m_ctx, shell, nullptr, 0);
        GEOSGeometry* point = GEOSGeom_createPointFromXY_r(m_ctx, x, y);
        const char inside = GEOSContains_r(m_ctx, poly, point);
        GEOSGeom_destroy_r(m_ctx, point);
        GEOSGeom_destroy_r(m_ctx, poly);
        return inside == 1;
    }

  private:
    GEOSContextHandle_t m_ctx;
};

}  // namespace

void PrintTo(const Topology& t, std::ostream* os) {
    *os << t.non_simple << " lines not simple; contacts:";
    for (const auto& [pair, count] : t.crossings)
        *os << " (" << pair.first << "," << pair.second << ")×" << count;
}

static bool same_point(double x, double y, const Point2& p) {
    return std::abs(x - p.x) < 1e-9 && std::abs(y - p.y) < 1e-9;
}

// Intersections between different lines (points, or overlapping pieces), not counting the
// end points the two lines share, and the lines that are not simple.
Topology judge(const PlanarMap& map) {
    const Geos geos;
    GEOSContextHandle_t ctx = geos.ctx();
    std::vector<GEOSGeometry*> lines;
    struct Bounds {
        double x0, y0, x1, y1;
    };
    std::vector<Bounds> boxes;
    Topology t;
    for (const Polyline& line : map.lines) {
        lines.push_back(line.size() >= 2 ? geos.line(line) : nullptr);
        Bounds b{1e300, 1e300, -1e300, -1e300};
        for (const Point2& p : line)
            b = {std::min(b.x0, p.x), std::min(b.y0, p.y), std::max(b.x1, p.x),
                 std::max(b.y1, p.y)};
        boxes.push_back(b);
        if (lines.back() != nullptr && GEOSisSimple_r(ctx, lines.back()) != 1) ++t.non_simple;
    }
    for (std::size_t i = 0; i < lines.size(); ++i) {
        for (std::size_t j = i + 1; j < lines.size(); ++j) {
            if (lines[i] == nullptr || lines[j] == nullptr) continue;
            const Bounds& a = boxes[i];
            const Bounds& b = boxes[j];
            if (a.x1 < b.x0 || b.x1 < a.x0 || a.y1 < b.y0 || b.y1 < a.y0) continue;
            if (GEOSIntersects_r(ctx, lines[i], lines[j]) != 1) continue;
            GEOSGeometry* x = GEOSIntersection_r(ctx, lines[i], lines[j]);
            const Polyline& li = map.lines[i];
            const Polyline& lj = map.lines[j];
            int count = 0;
            for (int k = 0; k < GEOSGetNumGeometries_r(ctx, x); ++k) {
                const GEOSGeometry* part = GEOSGetGeometryN_r(ctx, x, k);
                if (GEOSisEmpty_r(ctx, part) == 1) continue;
                if (GEOSGeomTypeId_r(ctx, part) == GEOS_POINT) {
                    double px = 0, py = 0;
                    GEOSGeomGetX_r(ctx, part, &px);
                    GEOSGeomGetY_r(ctx, part, &py);
                    bool shared = false;
                    for (const Point2& e : {li.front(), li.back()})
                        if (same_point(px, py, e) &&
                            (same_point(px, py, lj.front()) || same_point(px, py, lj.back())))
                            shared = true;
                    if (shared) continue;
                }
                ++count;
            }
            GEOSGeom_destroy_r(ctx, x);
            if (count > 0) t.crossings[{i, j}] = count;
        }
    }
    for (GEOSGeometry* g : lines)
        if (g != nullptr) GEOSGeom_destroy_r(ctx, g);
    return t;
}

// A region's boundary as one closed ring, for GEOS.
Polyline ring_of(const PlanarMap& map, const Region& region) {
    Polyline ring;
    for (const LineRef& ref : region.boundary) {
        Polyline line = map.lines[ref.line];
        if (ref.reversed) std::reverse(line.begin(), line.end());
        for (const Point2& p : line)
            if (ring.empty() || !(ring.back() == p)) ring.push_back(p);
    }
    if (!ring.empty() && !(ring.front() == ring.back())) ring.push_back(ring.front());
    return ring;
}

// The worst |ΔA| / A over the regions, areas from GEOS.
double worst_area_change_by_geos(const PlanarMap& before, const PlanarMap& after, double min_area) {
    const Geos geos;
    double worst = 0;
    for (const Region& region : before.regions) {
        const double a0 = geos.polygon_area(ring_of(before, region));
        if (std::abs(a0) <= min_area) continue;
        const double a1 = geos.polygon_area(ring_of(after, region));
        worst = std::max(worst, std::abs(a1 - a0) / a0);
    }
    return worst;
}
double geos_ring_area(const Polyline& ring) { return Geos().polygon_area(ring); }

bool geos_ring_contains(const Polyline& ring, const client::map::Point2& p) {
    return Geos().polygon_contains(ring, p.x, p.y);
}

}  // namespace fovea::test
