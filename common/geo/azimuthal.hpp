#pragma once
// The azimuthal equidistant projection centred on a fovea, through GeographicLib (the only
// place fovea sees GeographicLib): distances and azimuths from the centre are true, which is
// what the fisheye needs (DESIGN.md §5 step 2).

#include <memory>

#include "common/geo/map_data.hpp"

namespace fovea::common::geo {

/// A point on the projection plane, metres east (x) and north (y) of the centre.
struct PlaneXY {
    double x = 0;
    double y = 0;
};

class AzimuthalEquidistant {
  public:
    /// `centre` must be a valid lon/lat (throws common::UsageError otherwise).
    explicit AzimuthalEquidistant(const LonLat& centre);
    ~AzimuthalEquidistant();
    AzimuthalEquidistant(AzimuthalEquidistant&&) noexcept;
    AzimuthalEquidistant& operator=(AzimuthalEquidistant&&) noexcept;

    /// Projects `p` onto the plane: |xy| is the geodesic distance from the centre in metres,
    /// atan2(x, y) the azimuth at the centre. The antipode maps to a circle of ~20,000 km.
    PlaneXY forward(const LonLat& p) const;
    /// The lon/lat whose projection is `p` (metres from the centre; any finite value).
    LonLat reverse(const PlaneXY& p) const;
    /// The centre of the projection, as given.
    const LonLat& centre() const { return m_centre; }
    /// Geodesic distance in metres between two points (WGS84), GeographicLib's solver.
    static double geodesic_distance_m(const LonLat& a, const LonLat& b);

  private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
    LonLat m_centre;
};

}  // namespace fovea::common::geo
