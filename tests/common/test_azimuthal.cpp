// The azimuthal equidistant projection around a fovea keeps true distances and azimuths from
// it (DESIGN.md §5 step 2), judged against GeographicLib's own geodesic solver.

#include <gtest/gtest.h>

#include <GeographicLib/Geodesic.hpp>
#include <cmath>
#include <random>

#include "common/geo/azimuthal.hpp"
#include "common/util/errors.hpp"

namespace fovea::common::geo {
namespace {

constexpr double pi = 3.14159265358979323846;

/// `count` seeded random points within `max_m` metres of `centre`, placed by the direct
/// geodesic problem (azimuth uniform, distance uniform in [1 m, max_m]).
std::vector<LonLat> random_points_around(const LonLat& centre, double max_m, int count,
                                         std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> azimuth(-180, 180), distance(1, max_m);
    std::vector<LonLat> out;
    for (int i = 0; i < count; ++i) {
        LonLat p;
        GeographicLib::Geodesic::WGS84().Direct(centre.lat, centre.lon, azimuth(rng), distance(rng),
                                                p.lat, p.lon);
        out.push_back(p);
    }
    return out;
}

TEST(AzimuthalEquidistant, DistanceFromTheCentreIsTheGeodesicDistance) {
    const std::vector<LonLat> centres = {
        {-72.68, 41.76}, {0, 0}, {179.5, -10}, {-100, 70}, {12.5, 89.0}};
    for (const LonLat& c : centres) {
        const AzimuthalEquidistant projection(c);
        for (const LonLat& p : random_points_around(c, 2'000'000, 500, 7)) {
            const PlaneXY xy = projection.forward(p);
            double s12 = 0;
            GeographicLib::Geodesic::WGS84().Inverse(c.lat, c.lon, p.lat, p.lon, s12);
            EXPECT_NEAR(std::hypot(xy.x, xy.y), s12, 1e-9 * s12)
                << "centre " << c.lon << "," << c.lat << " point " << p.lon << "," << p.lat;
        }
    }
}

TEST(AzimuthalEquidistant, AzimuthFromTheCentreIsTrueAndNorthIsUp) {
    const LonLat hartford{-72.68, 41.76};
    const AzimuthalEquidistant projection(hartford);
    for (const LonLat& p : random_points_around(hartford, 2'000'000, 200, 11)) {
        const PlaneXY xy = projection.forward(p);
        double s12 = 0, azi1 = 0, azi2 = 0;
        GeographicLib::Geodesic::WGS84().Inverse(hartford.lat, hartford.lon, p.lat, p.lon, s12,
                                                 azi1, azi2);
        const double azimuth_deg = std::atan2(xy.x, xy.y) * 180 / pi;
        EXPECT_NEAR(std::remainder(azimuth_deg - azi1, 360.0), 0, 1e-9);
    }
    // A degree north is straight up the plane; a point east is to the right.
    const PlaneXY north = projection.forward({hartford.lon, hartford.lat + 1});
    EXPECT_NEAR(north.x, 0, 1e-6);
    EXPECT_GT(north.y, 110'000);
    EXPECT_GT(projection.forward({hartford.lon + 1, hartford.lat}).x, 80'000);
}

TEST(AzimuthalEquidistant, ReverseUndoesForward) {
    const LonLat centre{-72.68, 41.76};
    const AzimuthalEquidistant projection(centre);
    for (const LonLat& p : random_points_around(centre, 2'000'000, 200, 3)) {
        const LonLat back = projection.reverse(projection.forward(p));
        EXPECT_NEAR(back.lon, p.lon, 1e-9);
        EXPECT_NEAR(back.lat, p.lat, 1e-9);
    }
    const PlaneXY origin = projection.forward(centre);
    EXPECT_NEAR(origin.x, 0, 1e-9);
    EXPECT_NEAR(origin.y, 0, 1e-9);
    EXPECT_EQ(projection.centre(), centre);
}

TEST(AzimuthalEquidistant, GeodesicDistanceIsGeographicLibsInverse) {
    // Hartford to Boston: about 148 km.
    const LonLat hartford{-72.68, 41.76}, boston{-71.06, 42.36};
    const double d = AzimuthalEquidistant::geodesic_distance_m(hartford, boston);
    double s12 = 0;
    GeographicLib::Geodesic::WGS84().Inverse(hartford.lat, hartford.lon, boston.lat, boston.lon,
                                             s12);
    EXPECT_EQ(d, s12);
    EXPECT_NEAR(d, 148'000, 2'000);
}

TEST(AzimuthalEquidistant, RefusesACentreThatIsNotALonLat) {
    EXPECT_THROW(AzimuthalEquidistant({200, 0}), UsageError);
    EXPECT_THROW(AzimuthalEquidistant({0, -91}), UsageError);
    EXPECT_THROW(AzimuthalEquidistant({std::nan(""), 0}), UsageError);
    EXPECT_NO_THROW(AzimuthalEquidistant({-180, 90}));
}

}  // namespace
}  // namespace fovea::common::geo
