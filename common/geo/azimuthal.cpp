#include "common/geo/azimuthal.hpp"

#include <GeographicLib/AzimuthalEquidistant.hpp>
#include <GeographicLib/Geodesic.hpp>
#include <cmath>
#include <string>

#include "common/util/errors.hpp"

namespace fovea::common::geo {

struct AzimuthalEquidistant::Impl {
    // The projection keeps a reference to its Geodesic: WGS84() is a static that outlives it.
    GeographicLib::AzimuthalEquidistant projection{GeographicLib::Geodesic::WGS84()};
};

AzimuthalEquidistant::AzimuthalEquidistant(const LonLat& centre)
    : m_impl(std::make_unique<Impl>()), m_centre(centre) {
    const bool valid = std::isfinite(centre.lon) && std::isfinite(centre.lat) &&
                       centre.lon >= -180 && centre.lon <= 180 && centre.lat >= -90 &&
                       centre.lat <= 90;
    if (!valid)
        throw UsageError("azimuthal equidistant centre (lon " + std::to_string(centre.lon) +
                         ", lat " + std::to_string(centre.lat) +
                         ") is not a lon/lat in [-180, 180] x [-90, 90]");
}

AzimuthalEquidistant::~AzimuthalEquidistant() = default;
AzimuthalEquidistant::AzimuthalEquidistant(AzimuthalEquidistant&&) noexcept = default;
AzimuthalEquidistant& AzimuthalEquidistant::operator=(AzimuthalEquidistant&&) noexcept = default;

PlaneXY AzimuthalEquidistant::forward(const LonLat& p) const {
    PlaneXY out;
    // GeographicLib takes latitude before longitude.
    m_impl->projection.Forward(m_centre.lat, m_centre.lon, p.lat, p.lon, out.x, out.y);
    return out;
}

LonLat AzimuthalEquidistant::reverse(const PlaneXY& p) const {
    LonLat out;
    m_impl->projection.Reverse(m_centre.lat, m_centre.lon, p.x, p.y, out.lat, out.lon);
    return out;
}

double AzimuthalEquidistant::geodesic_distance_m(const LonLat& a, const LonLat& b) {
    double s12 = 0;
    GeographicLib::Geodesic::WGS84().Inverse(a.lat, a.lon, b.lat, b.lon, s12);
    return s12;
}

}  // namespace fovea::common::geo
