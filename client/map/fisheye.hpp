#pragma once
// The fisheye view of a map (DESIGN.md §5 step 2, issue 5; thesis Chapter 4): the azimuthal
// equidistant projection centred on the fovea (distances from the fovea are true), scaled so
// that the ground radius `extent_km` fills the window's inscribed circle of radius R, then the
// Sarkar–Brown polar transform
//
//     ρ' = R·(d+1)(ρ/R) / (d·ρ/R + 1),   0 ≤ ρ ≤ R
//
// which magnifies the centre d + 1 times, keeps ρ = 0 and ρ = R fixed and is monotone, so
// the context stays visible around the focus. Pixel coordinates: origin top-left, y down,
// north up, east right.

#include <vector>

#include "client/map/planar_map.hpp"
#include "common/geo/azimuthal.hpp"
#include "common/geo/map_data.hpp"

namespace fovea::client::map {

/// Sarkar–Brown polar distortion of a radius: `rho` in [0, R] (pixels), `R` > 0 the radius
/// that stays fixed, `d` ≥ 0 the distortion factor (0: identity; magnification d + 1 at the
/// centre). Arguments outside these domains are a caller's bug (common::InvariantError).
double sarkar_brown(double rho, double R, double d);

/// The fisheye of one fovea and window: lon/lat to pixels, and polylines densified and clipped.
class Fisheye {
  public:
    /// `fovea` a valid lon/lat; `distortion_d` ≥ 0 (the thesis uses 3); `extent_km` > 0 the
    /// ground radius that maps to the circle R = size_px / 2 inscribed in the square window of
    /// side `size_px` ≥ 1, centred at (size_px / 2, size_px / 2). Throws common::UsageError
    /// when a value is out of its domain.
    Fisheye(common::geo::LonLat fovea, double distortion_d, double extent_km, int size_px);

    /// The pixel position of `p`. Beyond the extent the radius is left undistorted (ρ' = ρ,
    /// continuous at R), so outside points stay outside the circle.
    Point2 map(const common::geo::LonLat& p) const;
    /// The lon/lat a window pixel shows: the inverse of map() (for picking a new fovea).
    common::geo::LonLat unmap(const Point2& pixel) const;
    /// The ground distance (metres) from the fovea to every point at image radius `rho_px`
    /// ≥ 0 from the centre: the azimuthal equidistant projection keeps distances from its
    /// centre true, so it is the radius before the distortion over the scale. A fixed pixel
    /// length along a radius covers ground_m_at_radius(ρ + L) − ground_m_at_radius(ρ), which
    /// grows from L / ((d + 1) · scale) at the fovea to (d + 1) · L / scale at the circle.
    double ground_m_at_radius(double rho_px) const;
    /// True when the ground distance of `p` from the fovea is at most the extent.
    bool inside(const common::geo::LonLat& p) const;
    /// The image of a polyline: each segment is taken as straight on the projection plane,
    /// subdivided until every mapped segment is at most `max_segment_px` (> 0) long, and
    /// clipped to the disc of radius R; each run inside the disc is one piece (a line that
    /// leaves and re-enters gives several). Clip points lie on the circle.
    std::vector<Polyline> map_polyline(const std::vector<common::geo::LonLat>& points,
                                       double max_segment_px = 1.0) const;

    /// The radius R of the circle in pixels.
    double radius_px() const { return m_radius_px; }
    /// The centre of the circle in pixels.
    Point2 centre_px() const { return m_centre_px; }
    /// The distortion factor d.
    double distortion() const { return m_d; }
    /// The ground radius that maps to R, in metres.
    double extent_m() const { return m_extent_m; }

  private:
    /// Projection plane point in pixels before the distortion, relative to the centre.
    Point2 plane_px(const common::geo::LonLat& p) const;
    /// The image of a plane point (pixels, relative to the centre) as window pixels.
    Point2 image(const Point2& q) const;
    /// The image of a plane point that lies on the circle, placed exactly on it.
    Point2 image_on_circle(const Point2& q) const;
    /// Appends the images of the plane segment a→b after `a`'s, subdivided to the bound.
    void densify(const Point2& a, const Point2& b, const Point2& image_a, const Point2& image_b,
                 double max_segment_px, Polyline& out) const;

    common::geo::AzimuthalEquidistant m_projection;
    double m_d;
    double m_extent_m;
    double m_radius_px;
    Point2 m_centre_px;
    double m_px_per_m;
};

}  // namespace fovea::client::map
