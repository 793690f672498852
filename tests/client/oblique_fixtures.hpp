#pragma once
// Fixtures for the world-view renderer tests: rendering a held set through render_view, and
// PSNR of 8-bit pictures over the whole image and the 64×64 window around the fovea.

#include <cmath>
#include <limits>

#include "client/render/render_view.hpp"
#include "tests/client/render_fixtures.hpp"

namespace fovea::test {

template <common::Coefficient C>
client::Image render_held(const Held<C>& held, const client::BakedTransferFunction& tf,
                          const client::RenderSettings& settings, client::RendererKind kind,
                          const common::FoveaPoint<3>& fovea,
                          client::RenderStats* stats = nullptr) {
    return client::render_view<C>(held.header, held.approximation, held.nodes, held.octree, tf,
                                  settings, kind, fovea, stats);
}

/// PSNR in dB of the 8-bit quantisations of two images over the pixel rectangle
/// [x0, x1) × [y0, y1) (clipped to the image); +inf when they are equal.
inline double psnr_8bit(const client::Image& a, const client::Image& b, int x0, int y0, int x1,
                        int y1) {
    const auto qa = client::to_rgb8(a), qb = client::to_rgb8(b);
    x0 = std::max(0, x0);
    y0 = std::max(0, y0);
    x1 = std::min(a.width, x1);
    y1 = std::min(a.height, y1);
    double sum = 0;
    std::size_t n = 0;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x)
            for (int c = 0; c < 3; ++c) {
                const std::size_t i = 3 * (static_cast<std::size_t>(y) * a.width + x) + c;
                const double d = double(qa[i]) - double(qb[i]);
                sum += d * d;
                ++n;
            }
    if (n == 0 || sum == 0) return std::numeric_limits<double>::infinity();
    return 10 * std::log10(255.0 * 255.0 / (sum / double(n)));
}

inline double psnr_8bit(const client::Image& a, const client::Image& b) {
    return psnr_8bit(a, b, 0, 0, a.width, a.height);
}

/// PSNR over the 64×64-pixel window centred on the fovea's projection.
inline double psnr_fovea_window(const client::Image& a, const client::Image& b,
                                const client::Camera& camera, const common::FoveaPoint<3>& fovea) {
    const common::Vec3 p = camera.project({fovea[0], fovea[1], fovea[2]});
    const int cx = static_cast<int>(std::floor(p[0])), cy = static_cast<int>(std::floor(p[1]));
    return psnr_8bit(a, b, cx - 32, cy - 32, cx + 32, cy + 32);
}

/// A preset transfer function over the volume's value range, opacity per smallest spacing
/// (the clients' default), baked.
inline client::BakedTransferFunction baked_preset(const common::Volume& v,
                                                  const std::string& preset = "mri-brain") {
    const auto [lo, hi] = v.value_range();
    const double unit = std::min({v.spacing()[0], v.spacing()[1], v.spacing()[2]});
    return client::BakedTransferFunction(client::TransferFunction::preset(preset, lo, hi, unit), lo,
                                         hi, common::is_integer(v.type()));
}

/// `v` stored with x reversed and the affine's x negated: the same anatomy, the storage of
/// HarvardOxford, AICHA, JHU and other templates.
inline common::Volume flipped_x_twin(const common::Volume& v) {
    common::Volume t(v.dims(), v.type(), v.spacing());
    const auto& d = v.dims();
    common::visit_samples(v, [&](const auto& src) {
        auto dst = t.samples<typename std::decay_t<decltype(src)>::value_type>();
        for (std::int64_t z = 0; z < d[2]; ++z)
            for (std::int64_t y = 0; y < d[1]; ++y)
                for (std::int64_t x = 0; x < d[0]; ++x)
                    dst[t.index(d[0] - 1 - x, y, z)] = src[v.index(x, y, z)];
    });
    // world(i) = M·(n − 1 − i): negate column x and move the origin to the far voxel.
    common::Affine a = v.affine();
    for (int r = 0; r < 3; ++r) {
        a.m[4 * r + 3] += a.m[4 * r] * double(d[0] - 1);
        a.m[4 * r] = -a.m[4 * r];
    }
    t.set_affine(a);
    return t;
}

/// The largest channel value (to check a picture is not blank).
inline double max_value(const client::Image& a) {
    double best = 0;
    for (float v : a.rgb) best = std::max(best, double(v));
    return best;
}

}  // namespace fovea::test
