#pragma once
// World-frame views (DESIGN.md §4 "View geometry", issue 9). Normative:
//
//   The camera lives in the data set's world frame (RAS mm; the affine maps voxel centres to
//   world, NRRD LPS is converted on read). A view is a unit direction d (rays travel along d)
//   and a unit up ⟂ d; right = d × up.
//     az=A,el=E[,roll=R]   d = (cos E cos A, cos E sin A, sin E); up = the part of +z
//                          perpendicular to d (at |E| = 90: +y), turned by R about d
//                          (right-handed: up' = cos R · up + sin R · right).
//     left  = +x (az 0)    right    = −x     posterior = +y     anterior = −y    (up +z)
//     superior = −z        inferior = +z                                         (up +y)
//     +x −x +y −y +z −z    the world axes, up as in az/el (+z; +y for ±z)
//   The volume box is [0, n] in grid coordinates g (voxel i spans [i, i + 1), so the fovea γ
//   of voxel i is i + ½), world = A·(g − ½). The image covers the bounding rectangle of the
//   projected corners of the box on (right, up); its longer side is `size` pixels (0: the
//   smallest voxel spacing per pixel, at most max_image_side pixels), the other side round(extent /
//   pixel) pixels, each side stretched to cover its extent exactly (zoom and pan then scale that
//   window about its centre and move it along right and up); pixel (c, r), row 0 on top, samples
//   the ray through its centre. A centre that falls exactly on a voxel face (even ratios of voxels
//   to pixels do that) takes the voxel to its right and below: every renderer samples at (c + ½ +
//   pixel_tie_nudge, r + ½ + pixel_tie_nudge), a rule stated in image terms so that a file and its
//   flipped-storage twin break ties alike.
//
// Camera turns that into rays in grid coordinates, which is where the renderers work: the ray
// of pixel-space point (x, y) (pixel centres at c + ½, r + ½) is
//     g(x, y, t) = origin + x · dx + y · dy + t · e,   t ∈ [0, depth_mm], t in world mm,
// with e = A⁻¹ d (grid units per mm). When e has one non-zero component the view looks along
// an index axis (the affine a permutation with flips, the common case) and the exact
// column renderers (thick rays) serve it; index_axis() says which.

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "common/volume/volume.hpp"

namespace fovea::client {

/// The longest image side a Camera makes, pixels (a size of 0 on a finely spaced volume would
/// otherwise ask for any number).
constexpr int max_image_side = 16384;

/// How far (pixels) right and down of its centre every renderer samples a pixel (see above).
constexpr double pixel_tie_nudge = 1e-9;

/// A viewing direction in world coordinates.
struct WorldView {
    common::Vec3 direction{1, 0, 0};  ///< unit; rays travel along it
    common::Vec3 up{0, 0, 1};         ///< unit, perpendicular to direction
    std::string name = "left";        ///< as given (a named view or az=…,el=…[,roll=…])
    double az_deg = 0, el_deg = 0, roll_deg = 0;  ///< the same view as angles
    /// Magnification (> 0): the image shows 1/zoom of the bounding rectangle, about its
    /// centre moved by the pan; the image size in pixels does not change.
    double zoom = 1;
    double pan_right_mm = 0, pan_up_mm = 0;  ///< pan of the image centre, world mm
    /// The image's right: direction × up.
    common::Vec3 right() const;
    bool operator==(const WorldView&) const = default;
};

/// The view of azimuth, elevation and roll in degrees (any finite values; el is clamped to
/// [−90, 90]).
WorldView view_from_angles(double az_deg, double el_deg, double roll_deg = 0);
/// The view of a direction and an up vector (any non-zero, non-parallel vectors; up is made
/// perpendicular to the direction); its angles are recovered. Throws common::UsageError for
/// degenerate input.
WorldView view_from_vectors(const common::Vec3& direction, const common::Vec3& up);
/// The view turned about the volume centre: first by `about_up_rad` about its up axis (the
/// direction turns toward right), then by `about_right_rad` about the new right axis (the
/// direction turns toward −up, up toward the old direction). Zoom and pan stay. The trackball
/// and the turntable both turn views this way.
WorldView turned(const WorldView& view, double about_up_rad, double about_right_rad = 0);
/// Parses `left|right|anterior|posterior|superior|inferior`, `+x|-x|+y|-y|+z|-z` (also `x`,
/// `y`, `z`) or `az=DEG,el=DEG[,roll=DEG]`; throws common::UsageError naming the text.
WorldView parse_world_view(std::string_view text);

/// An index-axis view: rays along +axis (sign +1) or −axis of the grid.
struct IndexAxis {
    int axis = 0;
    int sign = 1;
};

/// A view of one volume box: the image size and every pixel's ray in grid coordinates.
class Camera {
  public:
    /// `dims`: the original (unpadded) dims; `affine`: voxel index → world mm; `size` >= 0.
    /// Throws common::FormatError for a singular affine.
    Camera(const common::Dims3& dims, const common::Affine& affine, const WorldView& view,
           int size);

    int width() const { return m_width; }
    int height() const { return m_height; }
    const WorldView& view() const { return m_view; }
    /// The grid point of pixel-space point (x, y) on the front plane (t = 0).
    common::Vec3 ray_origin(double x, double y) const {
        return {m_origin[0] + x * m_dx[0] + y * m_dy[0], m_origin[1] + x * m_dx[1] + y * m_dy[1],
                m_origin[2] + x * m_dx[2] + y * m_dy[2]};
    }
    /// The view direction in world coordinates as the rays follow it (unit; d with the
    /// components an index-axis view snapped away removed).
    const common::Vec3& ray_world_direction() const { return m_world_direction; }
    /// The ray direction in grid units per world mm (A⁻¹ d).
    const common::Vec3& ray_direction() const { return m_e; }
    /// Length in mm of the depth range that holds the whole box.
    double depth_mm() const { return m_depth_mm; }
    /// Pixel-space (x, y) and depth t (mm) of a grid point: the inverse of ray_origin + t·e.
    common::Vec3 project(const common::Vec3& grid) const;
    /// The view's index axis, when every ray runs along one (to 1e-12 of its length).
    std::optional<IndexAxis> index_axis() const { return m_index_axis; }
    /// Side of a pixel in mm (right, up).
    double pixel_mm_x() const { return m_pixel_x; }
    double pixel_mm_y() const { return m_pixel_y; }
    /// Linear part of the affine (world mm per grid unit), row-major 3×3.
    const std::array<double, 9>& linear() const { return m_linear; }

  private:
    WorldView m_view;
    common::Affine m_affine;
    std::array<double, 9> m_linear{};
    common::Vec3 m_right{}, m_origin{}, m_dx{}, m_dy{}, m_e{}, m_world_direction{};
    double m_r_min = 0, m_u_max = 0, m_d_min = 0, m_depth_mm = 0;
    double m_pixel_x = 1, m_pixel_y = 1;
    int m_width = 1, m_height = 1;
    std::optional<IndexAxis> m_index_axis;
};

}  // namespace fovea::client
