#include "client/map/fisheye.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/util/errors.hpp"

namespace fovea::client::map {

namespace {

Point2 lerp(const Point2& a, const Point2& b, double t) {
    return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)};
}

double distance(const Point2& a, const Point2& b) { return std::hypot(b.x - a.x, b.y - a.y); }

/// The part [t0, t1] ⊂ [0, 1] of the segment a + t·(b − a) inside the disc |q| ≤ R, centred
/// at the origin; false when no part of positive length is inside.
bool clip_to_disc(const Point2& a, const Point2& b, double R, double& t0, double& t1) {
    const Point2 v{b.x - a.x, b.y - a.y};
    const double aa = v.x * v.x + v.y * v.y;
    const double c_a = a.x * a.x + a.y * a.y - R * R;
    const double c_b = b.x * b.x + b.y * b.y - R * R;
    if (aa == 0) return false;
    // |a + t v|² = R²  ⇔  aa t² + 2 h t + c_a = 0.
    const double h = a.x * v.x + a.y * v.y;
    const double disc = h * h - aa * c_a;
    if (disc <= 0) return false;
    const double s = std::sqrt(disc);
    // The stable pair of roots: one from the sum, the other from the product c_a / aa.
    const double q = -(h + std::copysign(s, h));
    double r0 = q / aa, r1 = q != 0 ? c_a / q : -r0;
    if (r0 > r1) std::swap(r0, r1);
    // An end point inside the disc is inside whatever rounding says about the roots.
    t0 = c_a <= 0 ? 0.0 : std::max(0.0, r0);
    t1 = c_b <= 0 ? 1.0 : std::min(1.0, r1);
    return t0 < t1;
}

// Subdivision stops here even if the bound is not met: 2^-48 of a segment is far below
// any pixel, and the limit keeps degenerate input from recursing without end.
constexpr int max_subdivision_depth = 48;

}  // namespace

double sarkar_brown(double rho, double R, double d) {
    FOVEA_CHECK(R > 0 && d >= 0 && rho >= 0 && rho <= R);
    const double u = rho / R;
    // Grouped so that u = 1 gives (d + 1) / (d + 1) = 1 exactly: the boundary stays fixed.
    return R * ((d + 1) * u / (d * u + 1));
}

Fisheye::Fisheye(common::geo::LonLat fovea, double distortion_d, double extent_km, int size_px)
    : m_projection(fovea),
      m_d(distortion_d),
      m_extent_m(extent_km * 1000.0),
      m_radius_px(size_px / 2.0),
      m_centre_px{size_px / 2.0, size_px / 2.0},
      m_px_per_m(0) {
    if (!(std::isfinite(distortion_d) && distortion_d >= 0))
        throw common::UsageError("fisheye distortion d " + std::to_string(distortion_d) +
                                 " must be a finite number >= 0");
    if (!(std::isfinite(extent_km) && extent_km > 0))
        throw common::UsageError("fisheye extent " + std::to_string(extent_km) +
                                 " km must be a finite number > 0");
    if (size_px < 1)
        throw common::UsageError("fisheye window size " + std::to_string(size_px) +
                                 " px must be at least 1");
    m_px_per_m = m_radius_px / m_extent_m;
}

Point2 Fisheye::plane_px(const common::geo::LonLat& p) const {
    const common::geo::PlaneXY xy = m_projection.forward(p);
    return {xy.x * m_px_per_m, xy.y * m_px_per_m};
}

Point2 Fisheye::image(const Point2& q) const {
    const double r = std::hypot(q.x, q.y);
    if (r == 0) return m_centre_px;
    const double r_image = r <= m_radius_px ? sarkar_brown(r, m_radius_px, m_d) : r;
    const double scale = r_image / r;
    // The plane has y north; pixels have y down.
    return {m_centre_px.x + q.x * scale, m_centre_px.y - q.y * scale};
}

Point2 Fisheye::image_on_circle(const Point2& q) const {
    const double r = std::hypot(q.x, q.y);
    if (r == 0) return m_centre_px;
    const double scale = m_radius_px / r;
    return {m_centre_px.x + q.x * scale, m_centre_px.y - q.y * scale};
}

Point2 Fisheye::map(const common::geo::LonLat& p) const { return image(plane_px(p)); }

common::geo::LonLat Fisheye::unmap(const Point2& pixel) const {
    // Pixels have y down, the plane y north.
    const double qx = pixel.x - m_centre_px.x, qy = m_centre_px.y - pixel.y;
    const double r_image = std::hypot(qx, qy);
    if (r_image == 0) return m_projection.centre();
    // Sarkar–Brown inverted: u' = (d+1)u / (du + 1)  ⇔  u = u' / (d + 1 − d u').
    double r = r_image;
    if (r_image <= m_radius_px) {
        const double u1 = r_image / m_radius_px;
        r = m_radius_px * u1 / (m_d + 1 - m_d * u1);
    }
    const double scale = r / r_image / m_px_per_m;
    return m_projection.reverse({qx * scale, qy * scale});
}

double Fisheye::ground_m_at_radius(double rho_px) const {
    FOVEA_CHECK(rho_px >= 0);
    double r = rho_px;
    if (rho_px <= m_radius_px) {
        // Sarkar–Brown inverted, as unmap() does.
        const double u1 = rho_px / m_radius_px;
        r = m_radius_px * u1 / (m_d + 1 - m_d * u1);
    }
    return r / m_px_per_m;
}

bool Fisheye::inside(const common::geo::LonLat& p) const {
    const common::geo::PlaneXY xy = m_projection.forward(p);
    return std::hypot(xy.x, xy.y) <= m_extent_m;
}

void Fisheye::densify(const Point2& a, const Point2& b, const Point2& image_a,
                      const Point2& image_b, double max_segment_px, Polyline& out) const {
    // Explicit stack of pending halves, nearest first, so the output stays in order.
    struct Part {
        Point2 a, b, image_a, image_b;
        int depth;
    };
    std::vector<Part> stack{{a, b, image_a, image_b, 0}};
    while (!stack.empty()) {
        const Part part = stack.back();
        stack.pop_back();
        if (distance(part.image_a, part.image_b) <= max_segment_px ||
            part.depth >= max_subdivision_depth) {
            out.push_back(part.image_b);
            continue;
        }
        // The midpoint of a chord of the disc is inside it: image() applies Sarkar–Brown.
        const Point2 m = lerp(part.a, part.b, 0.5);
        const Point2 image_m = image(m);
        stack.push_back({m, part.b, image_m, part.image_b, part.depth + 1});
        stack.push_back({part.a, m, part.image_a, image_m, part.depth + 1});
    }
}

std::vector<Polyline> Fisheye::map_polyline(const std::vector<common::geo::LonLat>& points,
                                            double max_segment_px) const {
    if (!(std::isfinite(max_segment_px) && max_segment_px > 0))
        throw common::UsageError("fisheye max segment length " + std::to_string(max_segment_px) +
                                 " px must be a finite number > 0");
    std::vector<Point2> plane;
    plane.reserve(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
        const Point2 q = plane_px(points[i]);
        if (!std::isfinite(q.x) || !std::isfinite(q.y))
            throw common::UsageError("fisheye polyline point " + std::to_string(i) +
                                     " is not a valid lon/lat");
        plane.push_back(q);
    }

    std::vector<Polyline> pieces;
    Polyline current;
    const auto finish_piece = [&] {
        if (current.size() >= 2) pieces.push_back(std::move(current));
        current.clear();
    };
    const double R = m_radius_px;
    for (std::size_t i = 0; i + 1 < plane.size(); ++i) {
        const Point2& a = plane[i];
        const Point2& b = plane[i + 1];
        if (a == b) {
            // A repeated point adds nothing, but may start a piece of its own.
            if (current.empty() && std::hypot(a.x, a.y) <= R) current.push_back(image(a));
            continue;
        }
        double t0 = 0, t1 = 1;
        if (!clip_to_disc(a, b, R, t0, t1)) {
            finish_piece();
            continue;
        }
        // Vertices keep their own image; clip points are put on the circle itself.
        const Point2 start = t0 == 0 ? a : lerp(a, b, t0);
        const Point2 end = t1 == 1 ? b : lerp(a, b, t1);
        const Point2 image_start = t0 == 0 ? image(a) : image_on_circle(start);
        const Point2 image_end = t1 == 1 ? image(b) : image_on_circle(end);
        if (t0 > 0 || current.empty()) {
            finish_piece();
            current.push_back(image_start);
        }
        densify(start, end, image_start, image_end, max_segment_px, current);
        if (t1 < 1) finish_piece();
    }
    finish_piece();
    return pieces;
}

}  // namespace fovea::client::map
