#pragma once
// VolpackRenderer: the shear-warp library VolPack (Lacroute & Levoy 1994; Debian's
// libvolpack1-dev) set up to draw the same picture as fovea's renderers, for the render
// benchmark (issue 4, thesis §2.3's comparison table).
//
// What "the same picture" takes:
//   - one 8-bit density per voxel (held in a 16-bit field, as VolPack's shader wants): u8 samples
//   as they are, other types mapped linearly from
//     their value range onto 0..255, the transfer function sampled at the matching values;
//   - opacity per voxel α = 1 − exp(−σ · spacing along the view), since VolPack composites one
//     sample per voxel slice with no length of its own;
//   - colour from a lookup shader indexed by the density itself (one material, no lighting),
//     which VolPack multiplies by α and composites front to back over black, as fovea does;
//   - the view along +x (up +z, right −y) through an orthographic window that is exactly the
//     volume's projection, so the image is the same size and framing as ViewGeometry's.
//
// Preprocessing (vpClassifyVolume: the run-length-encoded, classified copies of the volume) is
// a separate call from a frame (vpRenderClassifiedVolume) so that the two are timed apart.

#include <array>
#include <cstdint>
#include <vector>

#include "client/render/image.hpp"
#include "client/render/transfer_function.hpp"
#include "common/volume/volume.hpp"

// VolPack's context type, kept out of this header so that volpack.h stays in one file.
struct _vp_context;

namespace fovea::bench {

/// One VolPack context holding one volume, classified once and rendered any number of times.
/// Not copyable; one thread at a time (VolPack itself is single-threaded).
class VolpackRenderer {
  public:
    /// Copies `volume` as 8-bit densities and fills the classifier and shading tables from
    /// `tf` (which must cover the volume's value range). `width` × `height` is the output
    /// image; `max_ray_opacity` is VolPack's early-ray-termination threshold (the manual's
    /// recommended 0.95 by default; 1 disables it). Throws std::runtime_error on a VolPack error.
    VolpackRenderer(const common::Volume& volume, const client::BakedTransferFunction& tf,
                    int width, int height, double max_ray_opacity = 0.95);
    /// True when VolPack can hold a volume of `dims`: its raw-voxel size is an int of bytes,
    /// and each voxel takes 2 (1024³ is one byte too many).
    static bool holds(const common::Dims3& dims);
    ~VolpackRenderer();
    VolpackRenderer(const VolpackRenderer&) = delete;
    VolpackRenderer& operator=(const VolpackRenderer&) = delete;

    /// The preprocessing step: builds the classified volume. Returns its wall time in ms.
    double classify();
    /// One frame from the classified volume (classify() first). Returns its wall time in ms.
    double render();
    /// Looks along world direction `direction` with `up` (unit, perpendicular; identity-affine
    /// volumes, world = index × spacing), the window fitted to the projected box as
    /// client::Camera frames it. `width` × `height` must be the camera's image size.
    void set_view(const common::Vec3& direction, const common::Vec3& up, int width, int height);
    /// Changes the early-ray-termination threshold for the next frames (no reclassification).
    void set_max_ray_opacity(double max_ray_opacity);
    /// The last frame as a linear float image, row 0 at the top.
    client::Image image() const;

    /// The 8-bit density VolPack sees for a sample value, and the sample value it stands for.
    int density_of(double value) const;
    double value_of(int density) const;

  private:
    /// Describes the voxels, tables, view and image to the new context.
    void configure(const common::Vec3& spacing, double max_ray_opacity);
    void check(int result, const char* what) const;

    _vp_context* m_context = nullptr;
    common::Vec3 m_spacing{1, 1, 1};
    common::Dims3 m_dims{0, 0, 0};
    double m_lo = 0, m_hi = 0;               // sample values mapped to densities 0 and 255
    std::vector<std::uint16_t> m_densities;  // VolPack's raw voxels: one density each
    std::array<float, 256> m_opacity{};
    std::array<float, 3 * 256> m_colour{};
    int m_width = 0, m_height = 0;
    std::vector<std::uint8_t> m_pixels;
    bool m_classified = false;
};

}  // namespace fovea::bench
