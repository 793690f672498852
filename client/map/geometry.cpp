// Exact planar predicates: see geometry.hpp. Shewchuk, "Adaptive Precision Floating-Point
// Arithmetic and Fast Robust Geometric Predicates" (1997), for the filter bound and the
// expansion arithmetic.

#include "client/map/geometry.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace fovea::client::map {
namespace {

// TwoProduct: a·b = hi + lo exactly (fma computes a·b − hi without rounding the product).
void two_product(double a, double b, double& hi, double& lo) {
    hi = a * b;
    lo = std::fma(a, b, -hi);
}

// TwoSum: a + b = hi + lo exactly, for any order of magnitude.
void two_sum(double a, double b, double& hi, double& lo) {
    hi = a + b;
    const double bv = hi - a;
    const double av = hi - bv;
    lo = (a - av) + (b - bv);
}

// Adds b to the expansion e[0..n) (non-overlapping, increasing magnitude), in place; returns
// the new length. Zero components are dropped so the expansion stays short.
int grow_expansion(std::array<double, 16>& e, int n, double b) {
    double q = b;
    int m = 0;
    for (int i = 0; i < n; ++i) {
        double hi = 0;
        double lo = 0;
        two_sum(q, e[i], hi, lo);
        if (lo != 0) e[m++] = lo;
        q = hi;
    }
    if (q != 0) e[m++] = q;
    return m;
}

int sign_of(double v) { return (v > 0) - (v < 0); }

int orientation_exact(Point2 a, Point2 b, Point2 c) {
    // det = (ax − cx)(by − cy) − (ay − cy)(bx − cx), expanded so that every term is a product
    // of two input coordinates (the cx·cy terms cancel).
    const std::array<std::array<double, 3>, 6> terms{{{a.x, b.y, 1},
                                                      {a.x, c.y, -1},
                                                      {c.x, b.y, -1},
                                                      {a.y, b.x, -1},
                                                      {a.y, c.x, 1},
                                                      {c.y, b.x, 1}}};
    std::array<double, 16> e{};
    int n = 0;
    for (const auto& t : terms) {
        double hi = 0;
        double lo = 0;
        two_product(t[0] * t[2], t[1], hi, lo);  // t[2] = ±1 flips the sign exactly
        n = grow_expansion(e, n, lo);
        n = grow_expansion(e, n, hi);
    }
    return n == 0 ? 0 : sign_of(e[n - 1]);
}

// On a collinear configuration: whether p lies within the bounding box of [a, b] (exact
// comparisons), which then means it lies on the segment.
bool within_box(Point2 a, Point2 b, Point2 p) {
    return std::min(a.x, b.x) <= p.x && p.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= p.y &&
           p.y <= std::max(a.y, b.y);
}

}  // namespace

int orientation(Point2 a, Point2 b, Point2 c) {
    constexpr double eps = std::numeric_limits<double>::epsilon() / 2;  // 2^-53
    constexpr double err_bound = (3 + 16 * eps) * eps;
    const double left = (a.x - c.x) * (b.y - c.y);
    const double right = (a.y - c.y) * (b.x - c.x);
    const double det = left - right;
    const double magnitude = std::abs(left) + std::abs(right);
    if (std::abs(det) > err_bound * magnitude) return sign_of(det);
    return orientation_exact(a, b, c);
}

bool segments_intersect(Point2 a, Point2 b, Point2 c, Point2 d) {
    const int o1 = orientation(a, b, c);
    const int o2 = orientation(a, b, d);
    const int o3 = orientation(c, d, a);
    const int o4 = orientation(c, d, b);
    if (o1 * o2 < 0 && o3 * o4 < 0) return true;
    if (o1 == 0 && within_box(a, b, c)) return true;
    if (o2 == 0 && within_box(a, b, d)) return true;
    if (o3 == 0 && within_box(c, d, a)) return true;
    if (o4 == 0 && within_box(c, d, b)) return true;
    return false;
}

bool segments_cross_properly(Point2 a, Point2 b, Point2 c, Point2 d) {
    return orientation(a, b, c) * orientation(a, b, d) < 0 &&
           orientation(c, d, a) * orientation(c, d, b) < 0;
}

bool adjacent_segments_overlap(Point2 s, Point2 p, Point2 q) {
    if (orientation(s, p, q) != 0) return false;
    // Collinear through s: they overlap beyond s iff p and q leave s in the same direction.
    // The sign of a difference of two doubles is exact, so x decides unless the line is
    // vertical, then y.
    const int px = sign_of(p.x - s.x);
    const int qx = sign_of(q.x - s.x);
    if (px != 0 || qx != 0) return px == qx;
    const int py = sign_of(p.y - s.y);
    return py != 0 && py == sign_of(q.y - s.y);
}

double distance2_to_segment(Point2 p, Point2 a, Point2 b) {
    const double dx = b.x - a.x;
    const double dy = b.y - a.y;
    const double len2 = dx * dx + dy * dy;
    double t = 0;
    if (len2 > 0) t = std::clamp(((p.x - a.x) * dx + (p.y - a.y) * dy) / len2, 0.0, 1.0);
    const double ex = a.x + t * dx - p.x;
    const double ey = a.y + t * dy - p.y;
    return ex * ex + ey * ey;
}

}  // namespace fovea::client::map
