#pragma once
// Slices through the fovea (issue 12): the axial, coronal and sagittal planes of the data set's
// world frame (RAS), sampled from the super-voxel octree — each pixel the leaf that holds its
// voxel, so a slice costs what it shows and never a full inverse.
//
// Orientation. A screen direction is a world direction; it is taken along the index axis whose
// affine column is most nearly parallel to it (the affine is a permutation with flips for
// nearly every file; an oblique one is shown in its nearest index planes), reversed when that
// column points the other way, so a file stored flipped shows the same slice as its twin.
//
//   plane      right (radiological / neurological)   up          through
//   axial      −x, patient's left / +x, right         +y (A)      the fovea's z
//   coronal    −x / +x                                +z (S)      the fovea's y
//   sagittal   −y (posterior; anterior on the left)   +z (S)      the fovea's x
//
// Radiological (the default) puts the patient's right on the screen's left, as a film is read;
// neurological the other way. Pixels are square in mm: the axis of the larger spacing is
// stretched (nearest voxel), so a 1 × 1 × 3 mm volume does not look squashed.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "client/render/transfer_function.hpp"
#include "client/store/super_voxel_octree.hpp"
#include "common/volume/volume.hpp"
#include "common/wavelet/wavelet_volume.hpp"

namespace fovea::client {

enum class SlicePlane { axial, coronal, sagittal };
enum class SliceConvention { radiological, neurological };

/// "axial", "coronal", "sagittal".
std::string to_string(SlicePlane plane);

/// The world directions (RAS, unit) of a slice picture's right and up, as the table above says.
struct SliceScreen {
    common::Vec3 right{-1, 0, 0};
    common::Vec3 up{0, 1, 0};
};
SliceScreen slice_screen(SlicePlane plane, SliceConvention convention);

/// Which index axis each screen direction follows, and whether it runs backwards.
struct SliceAxes {
    int right_axis = 0;
    bool right_reversed = false;  ///< screen right goes down the index
    int up_axis = 1;
    bool up_reversed = false;  ///< screen up goes down the index
    int normal_axis = 2;       ///< the axis the slice is perpendicular to
    bool operator==(const SliceAxes&) const = default;
};

/// The axes of `plane` under `affine` (grid → world), as the table above says.
SliceAxes slice_axes(const common::Affine& affine, SlicePlane plane, SliceConvention convention);

/// An 8-bit gray picture, row 0 on top.
struct SliceImage {
    int width = 0, height = 0;
    std::vector<std::uint8_t> gray;
    bool operator==(const SliceImage&) const = default;
};

/// Where each pixel samples: the voxel of the original grid (the slice's own index fixed).
struct SliceSampling {
    SliceAxes axes;
    common::Dims3 dims{0, 0, 0};
    std::int64_t through = 0;  ///< the index along axes.normal_axis
    int width = 0, height = 0;
    /// The voxel pixel (c, r) shows.
    common::Position3 voxel(int c, int r) const;
    /// Where the centre of voxel `v`'s in-plane position lies on the slice, in continuous pixel
    /// coordinates ((0, 0) the top-left corner): voxel() of the pixel holding it gives back
    /// v's in-plane indices.
    std::array<double, 2> pixel_of(const common::Position3& v) const;
    /// Side of a pixel in mm along the slice's right and up (square up to the rounding of the
    /// stretched side), from the voxel spacing.
    double pixel_mm(const common::Vec3& spacing) const;
};

/// The sampling of the slice of `plane` through voxel `through` of a volume of `dims` and
/// `spacing` under `affine`.
SliceSampling slice_sampling(const common::Dims3& dims, const common::Vec3& spacing,
                             const common::Affine& affine, SlicePlane plane,
                             SliceConvention convention, const common::Position3& through);

/// 255 · (v − lo) / (hi − lo), rounded, clamped to 0 … 255 (a window/level display).
std::uint8_t slice_gray(double value, const TfRange& range);

/// The slice from the octree: each pixel the value of the leaf holding its voxel.
template <common::Coefficient C>
SliceImage render_slice(const SuperVoxelOctree<C>& octree, const SliceSampling& sampling,
                        const TfRange& range);

/// The same slice from a whole volume (the straightforward reference for render_slice).
SliceImage slice_of_volume(const common::Volume& volume, const SliceSampling& sampling,
                           const TfRange& range);

}  // namespace fovea::client
