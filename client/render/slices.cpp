#include "client/render/slices.hpp"

#include <algorithm>
#include <cmath>

#include "common/util/errors.hpp"
#include "common/util/parallel.hpp"

namespace fovea::client {

using common::Dims3;
using common::Position3;
using common::Vec3;

std::string to_string(SlicePlane plane) {
    switch (plane) {
        case SlicePlane::axial:
            return "axial";
        case SlicePlane::coronal:
            return "coronal";
        case SlicePlane::sagittal:
            return "sagittal";
    }
    return "?";
}

namespace {

/// The index axis whose affine column is most nearly parallel to world direction `w`, and
/// whether it points the other way. Ties go to the lower axis, for every file alike.
std::pair<int, bool> nearest_axis(const common::Affine& a, const Vec3& w, int skip_a, int skip_b) {
    int best = -1;
    double best_cos = -1;
    bool reversed = false;
    for (int j = 0; j < 3; ++j) {
        if (j == skip_a || j == skip_b) continue;
        const Vec3 column{a.m[j], a.m[4 + j], a.m[8 + j]};
        const double norm = std::hypot(column[0], column[1], column[2]);
        if (!(norm > 0)) continue;
        const double dot = (column[0] * w[0] + column[1] * w[1] + column[2] * w[2]) / norm;
        if (std::abs(dot) > best_cos + 1e-12) {
            best = j;
            best_cos = std::abs(dot);
            reversed = dot < 0;
        }
    }
    FOVEA_CHECK(best >= 0);
    return {best, reversed};
}

}  // namespace

SliceScreen slice_screen(SlicePlane plane, SliceConvention convention) {
    const double lr = convention == SliceConvention::radiological ? -1 : 1;
    switch (plane) {
        case SlicePlane::axial:
            return {{lr, 0, 0}, {0, 1, 0}};
        case SlicePlane::coronal:
            return {{lr, 0, 0}, {0, 0, 1}};
        case SlicePlane::sagittal:
            return {{0, -1, 0}, {0, 0, 1}};
    }
    return {};
}

SliceAxes slice_axes(const common::Affine& affine, SlicePlane plane, SliceConvention convention) {
    const auto [right, up] = slice_screen(plane, convention);
    // The up axis first among all three, then right among the other two: each screen direction
    // gets its own index axis even under an oblique affine.
    SliceAxes axes;
    const auto [u, u_reversed] = nearest_axis(affine, up, -1, -1);
    const auto [r, r_reversed] = nearest_axis(affine, right, u, -1);
    axes.up_axis = u;
    axes.up_reversed = u_reversed;
    axes.right_axis = r;
    axes.right_reversed = r_reversed;
    axes.normal_axis = 3 - u - r;
    return axes;
}

Position3 SliceSampling::voxel(int c, int r) const {
    const std::int64_t nr = dims[axes.right_axis], nu = dims[axes.up_axis];
    // Nearest voxel of the stretched grid: pixel centres (c + ½) · n / width.
    std::int64_t i = static_cast<std::int64_t>((c + 0.5) * double(nr) / double(width));
    std::int64_t k = static_cast<std::int64_t>((r + 0.5) * double(nu) / double(height));
    i = std::clamp<std::int64_t>(i, 0, nr - 1);
    k = std::clamp<std::int64_t>(k, 0, nu - 1);
    Position3 v{};
    v[axes.right_axis] = axes.right_reversed ? nr - 1 - i : i;
    // Row 0 is the top: the far end of the up direction.
    v[axes.up_axis] = axes.up_reversed ? k : nu - 1 - k;
    v[axes.normal_axis] = through;
    return v;
}

std::array<double, 2> SliceSampling::pixel_of(const Position3& v) const {
    const std::int64_t nr = dims[axes.right_axis], nu = dims[axes.up_axis];
    const std::int64_t i = axes.right_reversed ? nr - 1 - v[axes.right_axis] : v[axes.right_axis];
    const std::int64_t k = axes.up_reversed ? v[axes.up_axis] : nu - 1 - v[axes.up_axis];
    return {(double(i) + 0.5) * double(width) / double(nr),
            (double(k) + 0.5) * double(height) / double(nu)};
}

double SliceSampling::pixel_mm(const Vec3& spacing) const {
    return double(dims[axes.right_axis]) * spacing[axes.right_axis] / double(width);
}

SliceSampling slice_sampling(const Dims3& dims, const Vec3& spacing, const common::Affine& affine,
                             SlicePlane plane, SliceConvention convention,
                             const Position3& through) {
    SliceSampling s;
    s.axes = slice_axes(affine, plane, convention);
    s.dims = dims;
    s.through =
        std::clamp<std::int64_t>(through[s.axes.normal_axis], 0, dims[s.axes.normal_axis] - 1);
    const double sr = spacing[s.axes.right_axis], su = spacing[s.axes.up_axis];
    const double finest = std::min(sr, su) > 0 ? std::min(sr, su) : 1;
    s.width =
        std::max(1, static_cast<int>(std::lround(double(dims[s.axes.right_axis]) * sr / finest)));
    s.height =
        std::max(1, static_cast<int>(std::lround(double(dims[s.axes.up_axis]) * su / finest)));
    return s;
}

std::uint8_t slice_gray(double value, const TfRange& range) {
    if (!(range.hi > range.lo)) return value >= range.hi ? 255 : 0;
    const double t = (value - range.lo) / (range.hi - range.lo);
    if (!(t > 0)) return 0;  // also NaN
    if (t >= 1) return 255;
    return static_cast<std::uint8_t>(std::lround(255 * t));
}

namespace {

/// The slice whose pixel (c, r) shows value_at(voxel) through the gray window.
template <class ValueAt>
SliceImage fill_slice(const SliceSampling& s, const TfRange& range, ValueAt&& value_at) {
    SliceImage image{s.width, s.height,
                     std::vector<std::uint8_t>(std::size_t(s.width) * std::size_t(s.height))};
    for (int r = 0; r < s.height; ++r) {
        for (int c = 0; c < s.width; ++c) {
            image.gray[std::size_t(r) * std::size_t(s.width) + std::size_t(c)] =
                slice_gray(value_at(s.voxel(c, r)), range);
        }
    }
    return image;
}

}  // namespace

template <common::Coefficient C>
SliceImage render_slice(const SuperVoxelOctree<C>& octree, const SliceSampling& s,
                        const TfRange& range) {
    return fill_slice(s, range, [&](const Position3& v) {
        return static_cast<double>(octree.leaf_value(octree.find(v[0], v[1], v[2]).cell));
    });
}

SliceImage slice_of_volume(const common::Volume& volume, const SliceSampling& s,
                           const TfRange& range) {
    return fill_slice(s, range,
                      [&](const Position3& v) { return volume.value_at(v[0], v[1], v[2]); });
}

template SliceImage render_slice<std::int32_t>(const SuperVoxelOctree<std::int32_t>&,
                                               const SliceSampling&, const TfRange&);
template SliceImage render_slice<float>(const SuperVoxelOctree<float>&, const SliceSampling&,
                                        const TfRange&);

}  // namespace fovea::client
