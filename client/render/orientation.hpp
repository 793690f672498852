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
/// The letters of a slice picture (slice_screen: axial R/L and A/P, coronal R/L and S/I,
/// sagittal A/P and S/I, R/L per the convention).
EdgeLetters edge_letters(SlicePlane plane, SliceConvention convention);

}  // namespace fovea::client
