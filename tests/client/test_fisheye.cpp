// The fisheye view (DESIGN.md §5 step 2): the Sarkar–Brown transform, lon/lat to pixels
// around a fovea, and polylines densified to the pixel bound and clipped to the circle.

#include <gtest/gtest.h>

#include <cmath>

#include "client/map/fisheye.hpp"
#include "common/geo/azimuthal.hpp"
#include "common/util/errors.hpp"

namespace fovea::client::map {
namespace {

using common::geo::LonLat;

const LonLat hartford{-72.68, 41.76};

double radius(const Point2& p, const Point2& centre) {
    return std::hypot(p.x - centre.x, p.y - centre.y);
}

/// The lon/lat `distance_m` from `centre` along the azimuth `azimuth_deg` (through the
/// projection's own inverse, which is exact to nanometres).
LonLat at_distance(const LonLat& centre, double distance_m, double azimuth_deg) {
    const double a = azimuth_deg * 3.14159265358979323846 / 180;
    return common::geo::AzimuthalEquidistant(centre).reverse(
        {distance_m * std::sin(a), distance_m * std::cos(a)});
}

TEST(SarkarBrown, IsMonotoneInRho) {
    for (const double d : {0.0, 0.5, 3.0, 10.0}) {
        double previous = -1;
        for (int i = 0; i <= 10'000; ++i) {
            const double rho = 256.0 * i / 10'000;
            const double out = sarkar_brown(rho, 256, d);
            EXPECT_GT(out, previous) << "d " << d << " rho " << rho;
            EXPECT_LE(out, 256.0);
            previous = out;
        }
    }
}

TEST(SarkarBrown, FixesTheCentreAndTheBoundary) {
    for (const double d : {0.0, 1.0, 3.0, 7.25}) {
        for (const double R : {1.0, 256.0, 1e4}) {
            EXPECT_EQ(sarkar_brown(0, R, d), 0);
            EXPECT_EQ(sarkar_brown(R, R, d), R);
        }
    }
}

TEST(SarkarBrown, MagnifiesTheCentreByDPlusOne) {
    for (const double d : {0.0, 1.0, 3.0, 9.0}) {
        const double h = 1e-7 * 256;
        const double slope = (sarkar_brown(h, 256, d) - sarkar_brown(0, 256, d)) / h;
        EXPECT_NEAR(slope, d + 1, 1e-5 * (d + 1)) << "d " << d;
    }
}

TEST(SarkarBrown, WithZeroDistortionIsTheIdentity) {
    for (int i = 0; i <= 100; ++i) EXPECT_DOUBLE_EQ(sarkar_brown(i * 0.37, 37, 0), i * 0.37);
}

TEST(SarkarBrown, RefusesArgumentsOutsideItsDomain) {
    EXPECT_THROW(sarkar_brown(-1, 10, 3), common::InvariantError);
    EXPECT_THROW(sarkar_brown(11, 10, 3), common::InvariantError);
    EXPECT_THROW(sarkar_brown(1, 0, 3), common::InvariantError);
    EXPECT_THROW(sarkar_brown(1, 10, -1), common::InvariantError);
}

TEST(Fisheye, TheFoveaMapsToTheCentre) {
    const Fisheye f(hartford, 3, 100, 512);
    EXPECT_EQ(f.centre_px(), (Point2{256, 256}));
    EXPECT_DOUBLE_EQ(f.radius_px(), 256);
    const Point2 p = f.map(hartford);
    EXPECT_NEAR(p.x, 256, 1e-9);
    EXPECT_NEAR(p.y, 256, 1e-9);
}

TEST(Fisheye, APointAtTheExtentLiesOnTheCircle) {
    const Fisheye f(hartford, 3, 100, 512);
    for (double azimuth = 0; azimuth < 360; azimuth += 22.5) {
        const LonLat p = at_distance(hartford, 100'000, azimuth);
        EXPECT_NEAR(radius(f.map(p), f.centre_px()), 256, 1e-6) << azimuth;
        EXPECT_TRUE(f.inside(at_distance(hartford, 99'999, azimuth)));
        EXPECT_FALSE(f.inside(at_distance(hartford, 100'001, azimuth)));
    }
}

TEST(Fisheye, NorthIsUpEastIsRightAndTheCentreIsMagnified) {
    const Fisheye f(hartford, 3, 100, 512);
    // 10 m north: undistorted it would be 0.0256 px up; near the centre the fisheye
    // magnifies it about d + 1 = 4 times (exactly 4 / (1 + d·ρ/R), ρ/R = 1e-4).
    const double magnification = 4 / (1 + 3e-4);
    const Point2 north = f.map(at_distance(hartford, 10, 0));
    EXPECT_NEAR(north.x, 256, 1e-6);
    EXPECT_NEAR((256 - north.y) / 0.0256, magnification, 1e-6);
    const Point2 east = f.map(at_distance(hartford, 10, 90));
    EXPECT_NEAR((east.x - 256) / 0.0256, magnification, 1e-6);
    EXPECT_NEAR(east.y, 256, 1e-6);
    // Halfway to the extent: ρ/R = 1/2 gives ρ' = R·4·0.5 / 2.5 = 0.8 R.
    EXPECT_NEAR(radius(f.map(at_distance(hartford, 50'000, 200)), f.centre_px()), 0.8 * 256, 1e-6);
}

TEST(Fisheye, LongLinesAreDensifiedToThePixelBound) {
    const Fisheye f(hartford, 3, 300, 512);
    // Two straight-ish lines across the whole disc, given only by their end points.
    const std::vector<std::vector<LonLat>> lines = {
        {{-76.5, 41.76}, {-68.9, 41.76}},
        {{-75.0, 39.8}, {-70.2, 43.5}, {-72.6, 41.70}},
    };
    for (const double bound : {1.0, 0.25, 5.0}) {
        for (const auto& line : lines) {
            const auto pieces = f.map_polyline(line, bound);
            ASSERT_FALSE(pieces.empty());
            std::size_t points = 0;
            for (const Polyline& piece : pieces) {
                points += piece.size();
                for (std::size_t i = 0; i + 1 < piece.size(); ++i) {
                    EXPECT_LE(std::hypot(piece[i + 1].x - piece[i].x, piece[i + 1].y - piece[i].y),
                              bound + 1e-9);
                }
            }
            // The disc is 512 px across: the line needs hundreds of points at 1 px.
            EXPECT_GT(points, 300 / bound);
        }
    }
}

TEST(Fisheye, ClippingKeepsOnlyPiecesInsideTheCircle) {
    const Fisheye f(hartford, 3, 100, 512);
    const Point2 c = f.centre_px();
    // West to east through the centre, out to the north-east, back in, and out again.
    const std::vector<LonLat> line = {
        at_distance(hartford, 150'000, 270), at_distance(hartford, 150'000, 90),
        at_distance(hartford, 180'000, 30), at_distance(hartford, 50'000, 0),
        at_distance(hartford, 160'000, 315)};
    const auto pieces = f.map_polyline(line);
    ASSERT_EQ(pieces.size(), 2u);
    for (const Polyline& piece : pieces) {
        for (const Point2& p : piece) EXPECT_LE(radius(p, c), 256 + 1e-9);
        // Every piece starts and ends where the line crosses the circle.
        EXPECT_NEAR(radius(piece.front(), c), 256, 1e-9);
        EXPECT_NEAR(radius(piece.back(), c), 256, 1e-9);
    }
    // The first piece passes through the centre; the second turns at the inner vertex.
    const auto closest = [&](const Polyline& piece) {
        double best = 1e9;
        for (const Point2& p : piece) best = std::min(best, radius(p, c));
        return best;
    };
    EXPECT_LT(closest(pieces[0]), 1.0);
    EXPECT_NEAR(closest(pieces[1]), 0.8 * 256, 1e-6);
    // A line wholly outside gives nothing; one wholly inside keeps its end points.
    EXPECT_TRUE(
        f.map_polyline({at_distance(hartford, 150'000, 0), at_distance(hartford, 150'000, 20)})
            .empty());
    const LonLat a = at_distance(hartford, 20'000, 0), b = at_distance(hartford, 30'000, 120);
    const auto inside = f.map_polyline({a, b});
    ASSERT_EQ(inside.size(), 1u);
    EXPECT_EQ(inside[0].front(), f.map(a));
    EXPECT_EQ(inside[0].back(), f.map(b));
}

TEST(Fisheye, RefusesParametersOutsideTheirDomains) {
    EXPECT_THROW(Fisheye(hartford, -1, 100, 512), common::UsageError);
    EXPECT_THROW(Fisheye(hartford, 3, 0, 512), common::UsageError);
    EXPECT_THROW(Fisheye(hartford, 3, 100, 0), common::UsageError);
    EXPECT_THROW(Fisheye({-200, 0}, 3, 100, 512), common::UsageError);
    const Fisheye f(hartford, 3, 100, 512);
    EXPECT_THROW(f.map_polyline({hartford, hartford}, 0), common::UsageError);
}

TEST(Fisheye, UnmapInvertsMap) {
    const Fisheye f({-72.6851, 41.7637}, 3, 80, 512);
    for (const auto& p : {common::geo::LonLat{-72.6851, 41.7637}, common::geo::LonLat{-72.9, 41.5},
                          common::geo::LonLat{-72.1, 42.0}, common::geo::LonLat{-73.5, 41.2}}) {
        const auto back = f.unmap(f.map(p));
        EXPECT_NEAR(back.lon, p.lon, 1e-9);
        EXPECT_NEAR(back.lat, p.lat, 1e-9);
    }
}

}  // namespace
}  // namespace fovea::client::map
