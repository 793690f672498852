#pragma once
// Orientation letters: which anatomical direction each picture edge faces, in the data set's
// world frame (RAS mm). The window's overlay and the headless annotations share this rule, so
// the two never disagree about a view.

#include "client/render/slices.hpp"
#include "client/render/world_view.hpp"
#include "common/volume/volume.hpp"

namespace fovea::client {

/// The anatomical letter of the world axis most aligned with v (RAS: +x R, −x L, +y A, −y P,
/// +z S, −z I); an exact tie goes to the lower axis.
char axis_letter(const common::Vec3& v);

/// The letter at each edge of a picture: the direction that edge faces.
struct EdgeLetters {
    char right = 'L', left = 'R', top = 'S', bottom = 'I';
    bool operator==(const EdgeLetters&) const = default;
};

/// The letters of a picture whose screen right and up are these world directions.
EdgeLetters edge_letters(const common::Vec3& right, const common::Vec3& up);
/// The letters of a 3-D view (its right() and up).
EdgeLetters edge_letters(const WorldView& view);
/// The letters of a slice picture as drawn: its right and up run along index axes (SliceAxes,
/// the nearest ones to slice_screen's directions), so the letters are those of the affine's
/// columns for them — axial R/L and A/P, coronal R/L and S/I, sagittal A/P and S/I (R/L per
/// the convention) for any affine near a permutation, what the picture really shows for an
/// oblique one. fovea-view's slice panes letter their edges the same way.
EdgeLetters edge_letters(const SliceAxes& axes, const common::Affine& affine);

}  // namespace fovea::client
