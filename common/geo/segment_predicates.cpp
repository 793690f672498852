// The exact slow path of the double orientation filter in segment_predicates.hpp: Shewchuk,
// "Adaptive Precision Floating-Point Arithmetic and Fast Robust Geometric Predicates" (1997), for
// the filter bound and the expansion arithmetic.

#include "common/geo/segment_predicates.hpp"

#include <array>
#include <cmath>
#include <limits>

namespace fovea::common::geo::detail {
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

}  // namespace

int orientation_exact(double ax, double ay, double bx, double by, double cx, double cy) {
    // det = (ax − cx)(by − cy) − (ay − cy)(bx − cx), expanded so that every term is a product
    // of two input coordinates (the cx·cy terms cancel).
    const std::array<std::array<double, 3>, 6> terms{
        {{ax, by, 1}, {ax, cy, -1}, {cx, by, -1}, {ay, bx, -1}, {ay, cx, 1}, {cy, bx, 1}}};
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

}  // namespace fovea::common::geo::detail
