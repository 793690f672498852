// The area-preserving Bézier fit: see bezier_fit.hpp (thesis §4.3.3).

#include "client/map/smoothing/bezier_fit.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace fovea::client::map::smoothing {
namespace {

double cross(Point2 a, Point2 b) { return a.x * b.y - a.y * b.x; }
Point2 sub(Point2 a, Point2 b) { return {a.x - b.x, a.y - b.y}; }
double dist(Point2 a, Point2 b) {
    const Point2 d = sub(a, b);
    return std::hypot(d.x, d.y);
}

}  // namespace

double closed_area(const std::vector<Point2>& pts, Point2 c) {
    double twice = 0;
    for (std::size_t i = 0; i < pts.size(); ++i)
        twice += cross(sub(pts[i], c), sub(pts[(i + 1) % pts.size()], c));
    return twice / 2;
}

void sample_bezier(Point2 p0, Point2 p3, Point2 t0, Point2 t1, double alpha, double beta, int n,
                   std::vector<Point2>& out) {
    const Point2 p1{p0.x + alpha * t0.x, p0.y + alpha * t0.y};
    const Point2 p2{p3.x - beta * t1.x, p3.y - beta * t1.y};
    out.resize(static_cast<std::size_t>(n) + 1);
    out.front() = p0;
    for (int k = 1; k < n; ++k) {
        const double t = static_cast<double>(k) / n;
        const double u = 1 - t;
        const double b0 = u * u * u, b1 = 3 * u * u * t, b2 = 3 * u * t * t, b3 = t * t * t;
        out[k] = {b0 * p0.x + b1 * p1.x + b2 * p2.x + b3 * p3.x,
                  b0 * p0.y + b1 * p1.y + b2 * p2.y + b3 * p3.y};
    }
    out.back() = p3;
}

double max_segment(const std::vector<Point2>& pts) {
    double m = 0;
    for (std::size_t i = 0; i + 1 < pts.size(); ++i) m = std::max(m, dist(pts[i], pts[i + 1]));
    return m;
}

bool fit_bezier(Point2 in, Point2 out, Point2 t0, Point2 t1, int mode, double target, Point2 c,
                std::vector<Point2>& pts, BezierHandles* handles) {
    const double chord = dist(in, out);
    const double max_handle = max_handle_fraction * chord;
    auto area = [&](double alpha, double beta, int n) {
        sample_bezier(in, out, t0, t1, alpha, beta, n, pts);
        return closed_area(pts, c);
    };
    int n = std::max(1, static_cast<int>(std::ceil(chord / max_segment_px)));
    double alpha = 0, beta = 0;
    bool ok = false;
    // A fit whose samples are too far apart is solved again with more samples: the area of
    // the sampled polygon depends on the count.
    for (int attempt = 0; attempt < 4; ++attempt) {
        ok = false;
        if (mode < 0) {
            // α = β = s: area(s) = f0 + b s + a s², fitted from three samples.
            const double h = chord / 2;
            const double f0 = area(0, 0, n);
            const double f1 = area(h, h, n);
            const double f2 = area(2 * h, 2 * h, n);
            const double qa = (f2 - 2 * f1 + f0) / (2 * h * h);
            const double qb = (f1 - f0) / h - qa * h;
            const double qc = f0 - target;
            double root = -1;
            if (std::abs(qa) < 1e-12 * std::max(1.0, std::abs(qb))) {
                if (qb != 0) root = -qc / qb;
            } else {
                const double disc = qb * qb - 4 * qa * qc;
                if (disc >= 0) {
                    const double sq = std::sqrt(disc);
                    const double ra = (-qb - sq) / (2 * qa);
                    const double rb = (-qb + sq) / (2 * qa);
                    // The root closest to a third of the chord, the usual handle.
                    const double pref = chord / 3;
                    const bool a_ok = ra >= 0 && ra <= max_handle;
                    const bool b_ok = rb >= 0 && rb <= max_handle;
                    if (a_ok && b_ok)
                        root = std::abs(ra - pref) <= std::abs(rb - pref) ? ra : rb;
                    else if (a_ok)
                        root = ra;
                    else if (b_ok)
                        root = rb;
                }
            }
            if (root >= 0 && root <= max_handle) {
                alpha = beta = root;
                ok = true;
            }
        } else {
            alpha = handle_fractions[static_cast<std::size_t>(mode)] * chord;
            const double a0 = area(alpha, 0, n);
            const double a1 = area(alpha, 1, n);
            const double slope = a1 - a0;
            if (std::abs(slope) > 1e-12 * std::max(1.0, chord)) {
                beta = (target - a0) / slope;
                ok = beta >= 0 && beta <= max_handle;
            }
        }
        if (!ok) break;
        sample_bezier(in, out, t0, t1, alpha, beta, n, pts);
        const double longest = max_segment(pts);
        if (longest <= max_segment_px) break;
        n = std::max(n + 1, static_cast<int>(std::ceil(n * longest / max_segment_px)));
        ok = false;
    }
    if (ok && handles != nullptr) *handles = {alpha, beta};
    return ok;
}

}  // namespace fovea::client::map::smoothing
