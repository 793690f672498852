#pragma once
// Exact segment predicates for planar points of either coordinate kind, shared by the tile
// pyramid's crossing checks (GridPoint, 64-bit integers) and the map line smoothing's
// topology tests (client::map::Point2, doubles; thesis §4.3.2: a replacement is kept only if
// it creates no intersection). A topology test must not be fooled by rounding, so every
// yes/no answer here is exact:
//
// - Integer coordinates: the orientation determinant is formed in 128-bit arithmetic from
//   64-bit differences, exact while every coordinate satisfies |x| <= max_exact_integer
//   (2^62 − 1): the differences then fit in 64 bits and each product in 126. Callers keep
//   their coordinates in range (TilePyramid checks its grid extent against it).
// - Double coordinates: Shewchuk's filter. The plain double determinant decides when it is
//   clear of its error bound; otherwise the six products of the expanded determinant are
//   formed exactly with fma (TwoProduct) and summed exactly as a floating-point expansion,
//   whose sign is the sign of its largest component. Exact as long as no product underflows,
//   which pixel coordinates (|x| between 1e-150 and 1e150, or zero) never do.
//
// The point type P is any struct with members x and y of one of those kinds.

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace fovea::common::geo {

/// The largest |coordinate| for which the integer predicates are exact: 2^62 − 1.
inline constexpr std::int64_t max_exact_integer = (std::int64_t{1} << 62) - 1;

namespace detail {

template <class T>
int sign_of(T v) {
    return (v > T{0}) - (v < T{0});
}

/// Sign of (a − c) × (b − c) for integer coordinates within ±max_exact_integer. Exact.
inline int orientation_sign(std::int64_t ax, std::int64_t ay, std::int64_t bx, std::int64_t by,
                            std::int64_t cx, std::int64_t cy) {
    __extension__ using Wide = __int128;
    const Wide left = Wide{ax - cx} * Wide{by - cy};
    const Wide right = Wide{ay - cy} * Wide{bx - cx};
    return sign_of(left - right);
}

/// Sign of (a − c) × (b − c) for doubles by exact expansion arithmetic: the slow path of the
/// filter below, for nearly collinear points.
int orientation_exact(double ax, double ay, double bx, double by, double cx, double cy);

/// Sign of (a − c) × (b − c) for double coordinates, by Shewchuk's adaptive filter. Exact.
inline int orientation_sign(double ax, double ay, double bx, double by, double cx, double cy) {
    constexpr double eps = std::numeric_limits<double>::epsilon() / 2;  // 2^-53
    constexpr double err_bound = (3 + 16 * eps) * eps;
    const double left = (ax - cx) * (by - cy);
    const double right = (ay - cy) * (bx - cx);
    const double det = left - right;
    const double magnitude = std::abs(left) + std::abs(right);
    if (std::abs(det) > err_bound * magnitude) return sign_of(det);
    return orientation_exact(ax, ay, bx, by, cx, cy);
}

// On a collinear configuration: whether p lies within the bounding box of [a, b] (exact
// comparisons), which then means it lies on the segment.
template <class P>
bool within_box(const P& a, const P& b, const P& p) {
    return std::min(a.x, b.x) <= p.x && p.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= p.y &&
           p.y <= std::max(a.y, b.y);
}

}  // namespace detail

/// A planar point type the predicates take: members x and y, both std::int64_t or both double.
template <class P>
concept PlanarPoint = requires(const P& p) {
    requires std::same_as<std::remove_cvref_t<decltype(p.x)>, std::int64_t> ||
        std::same_as < std::remove_cvref_t<decltype(p.x)>,
    double > ;
    requires std::same_as<decltype(p.x), decltype(p.y)>;
};

/// Sign of the turn a → b → c: +1 when c lies to the left of the directed line a→b in (x, y)
/// axes (counter-clockwise if y points up), −1 to the right, 0 exactly collinear. Exact.
template <PlanarPoint P>
int orientation(const P& a, const P& b, const P& c) {
    return detail::orientation_sign(a.x, a.y, b.x, b.y, c.x, c.y);
}

/// Whether the closed segments [a, b] and [c, d] share at least one point (a crossing, a
/// touch, a shared end point or a collinear overlap). Exact.
template <PlanarPoint P>
bool segments_intersect(const P& a, const P& b, const P& c, const P& d) {
    // Closed segments that meet have overlapping boxes. For the smoothing's doubles, where a
    // disc's candidates are mostly apart, these exact comparisons refuse most pairs before any
    // orientation is formed (bench_map: the smoothing 2-4 % faster); the tile pyramid's
    // integer pairs mostly overlap, and there the test only cost time (about 10 %).
    if constexpr (std::is_floating_point_v<std::remove_cvref_t<decltype(a.x)>>) {
        if (std::max(a.x, b.x) < std::min(c.x, d.x) || std::max(c.x, d.x) < std::min(a.x, b.x) ||
            std::max(a.y, b.y) < std::min(c.y, d.y) || std::max(c.y, d.y) < std::min(a.y, b.y)) {
            return false;
        }
    }
    const int o1 = orientation(a, b, c);
    const int o2 = orientation(a, b, d);
    const int o3 = orientation(c, d, a);
    const int o4 = orientation(c, d, b);
    if (o1 * o2 < 0 && o3 * o4 < 0) return true;
    // Otherwise they meet only if an end point of one lies on the other.
    if (o1 == 0 && detail::within_box(a, b, c)) return true;
    if (o2 == 0 && detail::within_box(a, b, d)) return true;
    if (o3 == 0 && detail::within_box(c, d, a)) return true;
    if (o4 == 0 && detail::within_box(c, d, b)) return true;
    return false;
}

/// Whether [a, b] and [c, d] cross at a single point interior to both (no end point lies on
/// the other segment). Exact.
template <PlanarPoint P>
bool segments_cross_properly(const P& a, const P& b, const P& c, const P& d) {
    return orientation(a, b, c) * orientation(a, b, d) < 0 &&
           orientation(c, d, a) * orientation(c, d, b) < 0;
}

/// For two segments [s, p] and [s, q] that share the end point s: whether they share any
/// other point, i.e. they are collinear and leave s on the same side. Exact (false when p or
/// q equals s).
template <PlanarPoint P>
bool adjacent_segments_overlap(const P& s, const P& p, const P& q) {
    if (orientation(s, p, q) != 0) return false;
    // Collinear through s: they overlap beyond s iff p and q leave s in the same direction.
    // The sign of a difference is exact (for doubles too), so x decides unless the line is
    // vertical, then y.
    const int px = detail::sign_of(p.x - s.x);
    const int qx = detail::sign_of(q.x - s.x);
    if (px != 0 || qx != 0) return px == qx;
    const int py = detail::sign_of(p.y - s.y);
    return py != 0 && py == detail::sign_of(q.y - s.y);
}

}  // namespace fovea::common::geo
