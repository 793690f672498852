#include "tests/bench/volpack_renderer.hpp"

#include <volpack.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "client/render/world_view.hpp"

namespace fovea::bench {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// The single voxel field: the 8-bit density, which both classifies (opacity table) and shades
// (colour table), so VolPack needs neither normals nor gradients. It is stored in 16 bits
// because VolPack's lookup shader takes its index from a 2-byte field only (it is meant for
// encoded normals); its values stay 0..255.
using Voxel = std::uint16_t;
constexpr int density_field = 0;
constexpr int density_max = 255;

}  // namespace

VolpackRenderer::VolpackRenderer(const common::Volume& volume,
                                 const client::BakedTransferFunction& tf, int width, int height,
                                 double max_ray_opacity)
    : m_dims(volume.dims()), m_width(width), m_height(height) {
    if (width < 1 || height < 1) throw std::runtime_error("VolpackRenderer: empty image size");
    const auto [lo, hi] = volume.value_range();
    if (volume.type() == common::ScalarType::u8) {
        m_lo = 0;
        m_hi = 255;
    } else {
        m_lo = lo;
        m_hi = hi > lo ? hi : lo + 1;
    }

    const std::int64_t count = volume.voxel_count();
    if (!holds(volume.dims())) throw std::runtime_error("VolpackRenderer: volume too big");
    m_densities.resize(static_cast<std::size_t>(count));
    common::visit_samples(volume, [&](const auto& samples) {
        using T = typename std::decay_t<decltype(samples)>::value_type;
        for (std::size_t i = 0; i < m_densities.size(); ++i) {
            if constexpr (std::is_same_v<T, std::uint8_t>) {
                m_densities[i] = samples[i];  // u8 densities are the samples themselves
            } else {
                m_densities[i] = static_cast<Voxel>(density_of(double(samples[i])));
            }
        }
    });

    // VolPack takes one opacity per voxel sample; a voxel slice along the view is one spacing
    // thick, so the emission–absorption segment of that length gives the exact α.
    const double spacing = volume.spacing()[0];
    for (int d = 0; d <= density_max; ++d) {
        const client::TfSample& s = tf.lookup(value_of(d));
        m_opacity[d] = static_cast<float>(1.0 - std::exp(-double(s.sigma) * spacing));
        // VolPack's shading tables hold colours on the 0..255 scale of its 8-bit pixels.
        m_colour[3 * d + 0] = 255.f * s.r;
        m_colour[3 * d + 1] = 255.f * s.g;
        m_colour[3 * d + 2] = 255.f * s.b;
    }

    m_context = vpCreateContext();
    if (m_context == nullptr) throw std::runtime_error("VolPack: vpCreateContext failed");
    // A half-built context is VolPack's to free: the destructor does not run after a throw.
    try {
        configure(volume.spacing(), max_ray_opacity);
    } catch (...) {
        vpDestroyContext(m_context);
        throw;
    }
}

bool VolpackRenderer::holds(const common::Dims3& dims) {
    // VolPack's raw-voxel size argument is an int, in bytes.
    return common::voxel_count(dims) * std::int64_t(sizeof(Voxel)) <= std::int64_t{0x7fffffff};
}

void VolpackRenderer::configure(const common::Vec3& sp, double max_ray_opacity) {
    m_spacing = sp;
    check(vpSetVolumeSize(m_context, int(m_dims[0]), int(m_dims[1]), int(m_dims[2])),
          "vpSetVolumeSize");
    const int bytes = int(sizeof(Voxel));
    check(vpSetVoxelSize(m_context, bytes, 1, 1, 1), "vpSetVoxelSize");
    check(vpSetVoxelField(m_context, density_field, bytes, 0, density_max), "vpSetVoxelField");
    check(vpSetRawVoxels(m_context, m_densities.data(), int(m_densities.size()) * bytes, bytes,
                         int(m_dims[0]) * bytes, int(m_dims[0] * m_dims[1]) * bytes),
          "vpSetRawVoxels");
    check(
        vpSetClassifierTable(m_context, 0, density_field, m_opacity.data(), int(sizeof(m_opacity))),
        "vpSetClassifierTable");
    // Only voxels of zero opacity are dropped from the run-length encoding: the picture stays
    // the transfer function's, and VolPack still skips the empty space around the object.
    check(vpSetd(m_context, VP_MIN_VOXEL_OPACITY, 0.0), "vpSetd(VP_MIN_VOXEL_OPACITY)");
    check(vpSetd(m_context, VP_MAX_RAY_OPACITY, max_ray_opacity), "vpSetd(VP_MAX_RAY_OPACITY)");
    check(vpSetLookupShader(m_context, 3, 1, density_field, m_colour.data(), int(sizeof(m_colour)),
                            0, nullptr, 0),
          "vpSetLookupShader");

    // VolPack's object coordinates fit the volume into the unit cube keeping its proportions in
    // voxels (the most voxels span 1); the model matrix turns those into physical proportions,
    // axis i scaled by spacing_i · n_max / extent_max (1 for isotropic voxels).
    const double ex = double(m_dims[0]) * sp[0], ey = double(m_dims[1]) * sp[1],
                 ez = double(m_dims[2]) * sp[2];
    const double longest = std::max({ex, ey, ez});
    const double most = double(std::max({m_dims[0], m_dims[1], m_dims[2]}));
    check(vpCurrentMatrix(m_context, VP_MODEL), "vpCurrentMatrix(VP_MODEL)");
    check(vpIdentityMatrix(m_context), "vpIdentityMatrix");
    check(
        vpScale(m_context, sp[0] * most / longest, sp[1] * most / longest, sp[2] * most / longest),
        "vpScale");

    // View +x: rays travel toward +x, up is +z, right is −y (view.hpp). VolPack's eye looks
    // down −z_eye, so x_eye = −y, y_eye = z and z_eye = −x, a proper rotation (det 1).
    vpMatrix4 view = {{0, -1, 0, 0}, {0, 0, 1, 0}, {-1, 0, 0, 0}, {0, 0, 0, 1}};
    check(vpCurrentMatrix(m_context, VP_VIEW), "vpCurrentMatrix(VP_VIEW)");
    check(vpSetMatrix(m_context, view), "vpSetMatrix");

    // The window is the volume's projection (right extent ey, up extent ez), so the volume
    // fills the image as ViewGeometry frames it; depth covers the whole box.
    check(vpCurrentMatrix(m_context, VP_PROJECT), "vpCurrentMatrix(VP_PROJECT)");
    check(vpIdentityMatrix(m_context), "vpIdentityMatrix");
    const double hx = 0.5 * ey / longest, hy = 0.5 * ez / longest;
    check(vpWindow(m_context, VP_PARALLEL, -hx, hx, -hy, hy, -1.0, 1.0), "vpWindow");
    check(vpCurrentMatrix(m_context, VP_MODEL), "vpCurrentMatrix(VP_MODEL)");

    m_pixels.assign(static_cast<std::size_t>(3) * m_width * m_height, 0);
    check(vpSetImage(m_context, m_pixels.data(), m_width, m_height, 3 * m_width, VP_RGB),
          "vpSetImage");
}

VolpackRenderer::~VolpackRenderer() {
    if (m_context != nullptr) vpDestroyContext(m_context);
}

void VolpackRenderer::check(int result, const char* what) const {
    if (result != VP_OK) {
        throw std::runtime_error(std::string("VolPack: ") + what + ": " +
                                 vpGetErrorString(static_cast<vpResult>(result)));
    }
}

int VolpackRenderer::density_of(double value) const {
    const double d = std::round((value - m_lo) * double(density_max) / (m_hi - m_lo));
    return static_cast<int>(std::clamp(d, 0.0, double(density_max)));
}

double VolpackRenderer::value_of(int density) const {
    return m_lo + double(density) * (m_hi - m_lo) / double(density_max);
}

double VolpackRenderer::classify() {
    const auto t0 = Clock::now();
    check(vpClassifyVolume(m_context), "vpClassifyVolume");
    m_classified = true;
    return ms_since(t0);
}

double VolpackRenderer::render() {
    if (!m_classified) throw std::runtime_error("VolpackRenderer: render() before classify()");
    const auto t0 = Clock::now();
    check(vpRenderClassifiedVolume(m_context), "vpRenderClassifiedVolume");
    return ms_since(t0);
}

void VolpackRenderer::set_view(const common::Vec3& d, const common::Vec3& up, int width,
                               int height) {
    const common::Vec3 right = client::view_from_vectors(d, up).right();
    // Eye coordinates: x_eye = right, y_eye = up, z_eye = −d (VolPack's eye looks down −z).
    vpMatrix4 view = {{right[0], right[1], right[2], 0},
                      {up[0], up[1], up[2], 0},
                      {-d[0], -d[1], -d[2], 0},
                      {0, 0, 0, 1}};
    check(vpCurrentMatrix(m_context, VP_VIEW), "vpCurrentMatrix(VP_VIEW)");
    check(vpSetMatrix(m_context, view), "vpSetMatrix");
    // The box in VolPack's model units (the longest physical extent spans 1), projected.
    const common::Vec3 half{0.5 * double(m_dims[0]) * m_spacing[0],
                            0.5 * double(m_dims[1]) * m_spacing[1],
                            0.5 * double(m_dims[2]) * m_spacing[2]};
    const double longest = 2 * std::max({half[0], half[1], half[2]});
    double hx = 0, hy = 0;
    for (int c = 0; c < 8; ++c) {
        const common::Vec3 p{(c & 1 ? 1 : -1) * half[0] / longest,
                             (c & 2 ? 1 : -1) * half[1] / longest,
                             (c & 4 ? 1 : -1) * half[2] / longest};
        hx = std::max(hx, std::abs(p[0] * right[0] + p[1] * right[1] + p[2] * right[2]));
        hy = std::max(hy, std::abs(p[0] * up[0] + p[1] * up[1] + p[2] * up[2]));
    }
    check(vpCurrentMatrix(m_context, VP_PROJECT), "vpCurrentMatrix(VP_PROJECT)");
    check(vpIdentityMatrix(m_context), "vpIdentityMatrix");
    check(vpWindow(m_context, VP_PARALLEL, -hx, hx, -hy, hy, -1.0, 1.0), "vpWindow");
    check(vpCurrentMatrix(m_context, VP_MODEL), "vpCurrentMatrix(VP_MODEL)");
    m_width = width;
    m_height = height;
    m_pixels.assign(static_cast<std::size_t>(3) * m_width * m_height, 0);
    check(vpSetImage(m_context, m_pixels.data(), m_width, m_height, 3 * m_width, VP_RGB),
          "vpSetImage");
}

void VolpackRenderer::set_max_ray_opacity(double max_ray_opacity) {
    check(vpSetd(m_context, VP_MAX_RAY_OPACITY, max_ray_opacity), "vpSetd(VP_MAX_RAY_OPACITY)");
}

client::Image VolpackRenderer::image() const {
    // VolPack's scanline 0 is the bottom of the window (its y_eye grows upward).
    client::Image out(m_width, m_height);
    for (int y = 0; y < m_height; ++y) {
        const std::uint8_t* row =
            m_pixels.data() + static_cast<std::size_t>(3) * m_width * (m_height - 1 - y);
        float* dst = out.pixel(0, y);
        for (int i = 0; i < 3 * m_width; ++i) dst[i] = float(row[i]) / 255.f;
    }
    return out;
}

}  // namespace fovea::bench
