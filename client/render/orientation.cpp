#include "client/render/orientation.hpp"

#include <cmath>

namespace fovea::client {

using common::Vec3;

char axis_letter(const Vec3& v) {
    int k = 0;
    for (int i = 1; i < 3; ++i)
        if (std::abs(v[i]) > std::abs(v[k])) k = i;
    static constexpr char pos[] = {'R', 'A', 'S'}, neg[] = {'L', 'P', 'I'};
    return v[k] >= 0 ? pos[k] : neg[k];
}

EdgeLetters edge_letters(const Vec3& right, const Vec3& up) {
    return {axis_letter(right), axis_letter({-right[0], -right[1], -right[2]}), axis_letter(up),
            axis_letter({-up[0], -up[1], -up[2]})};
}

EdgeLetters edge_letters(const WorldView& view) { return edge_letters(view.right(), view.up); }

EdgeLetters edge_letters(const SliceAxes& axes, const common::Affine& affine) {
    const auto column = [&](int axis, bool reversed) {
        const double sign = reversed ? -1 : 1;
        return Vec3{sign * affine.m[axis], sign * affine.m[4 + axis], sign * affine.m[8 + axis]};
    };
    return edge_letters(column(axes.right_axis, axes.right_reversed),
                        column(axes.up_axis, axes.up_reversed));
}

}  // namespace fovea::client
