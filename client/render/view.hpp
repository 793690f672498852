#pragma once
// View geometry and render settings shared by every renderer (issue 4, normative):
//
//   view +x looks along +x (rays travel toward +x). Up is +z for the ±x and ±y views and +y
//   for the ±z views; right = view × up; row 0 is the top. The image keeps the physical
//   aspect ratio (voxel spacing); its longer side is `size` pixels (0: one pixel per voxel
//   column along the physically longer side); a pixel samples the rendered voxel columns at
//   its centre, nearest.
//
// Renderers work on the column image: one value per voxel column (right index, up index)
// in the volume's own index order; ViewGeometry maps it to the output image.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "client/render/image.hpp"
#include "client/render/world_view.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/util/large_buffer.hpp"
#include "common/volume/volume.hpp"
#include "common/wavelet/wavelet_layout.hpp"

namespace fovea::client {

enum class ViewAxis { pos_x, neg_x, pos_y, neg_y, pos_z, neg_z };

/// Parses "+x", "-x", "+y", "-y", "+z", "-z" (also "x" for "+x"); throws common::UsageError.
ViewAxis parse_view(std::string_view text);
std::string to_string(ViewAxis view);

/// The axes of a view in volume index space.
struct ViewFrame {
    int axis = 0;         ///< the view axis a
    int sign = 1;         ///< +1: rays travel toward +a
    int right_axis = 1;   ///< the image's right axis r
    int right_sign = -1;  ///< +1: image x grows with the r index
    int up_axis = 2;      ///< the image's up axis (always positive)
};
ViewFrame view_frame(ViewAxis view);

/// Fovea emphasis (thesis §2.2.3), every factor constant over a super-voxel (taken at its
/// centre), so one step per super-voxel stays exact:
///   weight = (1 + (gain − 1) · exp(−d² / (2 radius²)))            emphasis, d in mm
///          · (near and translucent ? occluder_factor : 1)          translucent occluders
///          · (near and cutaway and ρ⊥ < cutaway_radius ? 0 : 1)    cut-away
/// where "near" is a super-voxel whose centre lies before the fovea along the view, d its
/// centre's distance to the fovea and ρ⊥ that distance across the view (both in mm, from voxel
/// indices × spacing). σ is multiplied by the weight.
struct Emphasis {
    bool enabled = false;
    double gain = 4;        ///< σ factor at the fovea, >= 0
    double radius_mm = 20;  ///< Gaussian radius of the emphasis, > 0
    bool translucent = false;
    double occluder_factor = 0.25;  ///< σ factor for super-voxels in front of the fovea, [0, 1]
    bool cutaway = false;
    double cutaway_radius_mm = 25;  ///< radius of the cut-away cylinder around the view line
    bool any() const { return enabled || translucent || cutaway; }
};

/// Parses "--emphasis" text: comma-separated items `gain=G`, `radius=R`, `translucent[=F]`,
/// `cutaway[=R]`, or `on`/`off`; throws common::UsageError naming the item.
Emphasis parse_emphasis(std::string_view text);

struct RenderSettings {
    /// The view in the data set's world frame (world_view.hpp); what users choose.
    WorldView view;
    /// The index axis the column renderers (thick rays, leaf caster, straightforward) look
    /// along; render_view sets it from the camera when the world view is an index-axis view.
    ViewAxis index_view = ViewAxis::pos_x;
    int size = 0;  ///< longer side in pixels; 0 = one pixel per voxel column
    std::array<float, 3> background{0, 0, 0};
    Emphasis emphasis;
    bool post_filter = false;  ///< low-pass filter following super-voxel size (thesis §2.2.4)
    int threads = 0;           ///< 0 = all cores
    /// Oblique views: the largest colour error (0..1, any channel) the adaptive renderer
    /// accepts when it interpolates a tile instead of tracing it, in the periphery; within
    /// `oblique_fovea_radius_px` of the fovea's projection it accepts an eighth of that.
    double oblique_tolerance = 16.0 / 255;
    double oblique_fovea_radius_px = 48;
};

/// Work counters of one render.
struct RenderStats {
    std::uint64_t visits = 0;       ///< ray × super-voxel steps (thick rays, leaf caster) or
                                    ///< voxel steps (straightforward)
    std::uint64_t rays = 0;         ///< rays traced (thick rays count every bundle)
    std::uint64_t splits = 0;       ///< thick-ray splits into four; oblique: image-tile splits
    std::uint64_t warp_pixels = 0;  ///< oblique: pixels interpolated between traced rays
    bool oblique = false;           ///< the view took the oblique path (no index axis)
    double render_ms = 0;
};

/// The column grid and output image of a view of a volume.
class ViewGeometry {
  public:
    ViewGeometry(const common::Dims3& dims, const common::Vec3& spacing, ViewAxis view, int size);
    const ViewFrame& frame() const { return m_frame; }
    /// Columns along the image's right and up axes (the volume's dims on those axes).
    std::int64_t columns_right() const { return m_columns_right; }
    std::int64_t columns_up() const { return m_columns_up; }
    int width() const { return m_width; }
    int height() const { return m_height; }
    /// The column (right index, up index in volume index order) output pixel (x, y) samples.
    std::pair<std::int64_t, std::int64_t> column_of_pixel(int x, int y) const;

  private:
    ViewFrame m_frame;
    std::int64_t m_columns_right = 0, m_columns_up = 0;
    int m_width = 0, m_height = 0;
};

/// Per-column results: colour in front of and behind the fovea (for thick rays; references
/// fill `near` only with the whole ray and leave far transparent), as doubles.
struct ColumnImage {
    std::int64_t right = 0, up = 0;
    struct Column {
        double r = 0, g = 0, b = 0, t = 1;
    };
    // Big buffers (16 MiB of columns for a 512² view) come populated from the kernel, which
    // costs a sixth of touching fresh pages one by one; a ColumnImage kept between frames
    // (FrameBuffers) costs no page faults after the first.
    common::LargeVector<Column> near, far;
    /// Side in voxels of the finest super-voxel each column met (for the post filter).
    common::LargeVector<std::int32_t> finest;
    ColumnImage() = default;
    ColumnImage(std::int64_t r, std::int64_t u) { reset(r, u); }
    /// r × u clear columns, in the buffers it already has where they are large enough.
    void reset(std::int64_t r, std::int64_t u) {
        right = r;
        up = u;
        const auto n = static_cast<std::size_t>(r * u);
        near.assign(n, Column{});
        far.assign(n, Column{});
        finest.assign(n, 1);
    }
    std::size_t index(std::int64_t ir, std::int64_t iu) const {
        return static_cast<std::size_t>(ir + right * iu);
    }
};

/// The low-pass post filter (thesis §2.2.4): a box blur of an interleaved RGB grid (x fastest,
/// `width` × `height`) whose half-width at each point is `half_width` there (0: untouched).
void variable_box_blur(common::LargeVector<float>& rgb, std::int64_t width, std::int64_t height,
                       const std::vector<std::int32_t>& half_width);

/// Composites near over far over the background per column and applies the post filter when
/// asked: 3 floats (r, g, b) per column, index ir + right · iu.
common::LargeVector<float> composite_columns(const ColumnImage& columns,
                                             const RenderSettings& settings);
/// The same into `out`, reusing its buffer.
void composite_columns(const ColumnImage& columns, const RenderSettings& settings,
                       common::LargeVector<float>& out);

/// Composites near over far over the background per column, applies the post filter when
/// asked, and samples the columns into the output image.
Image finish_image(const ColumnImage& columns, const ViewGeometry& geometry,
                   const RenderSettings& settings);
/// Samples a composite (3 floats a column, index ir + right · iu) into the output image.
Image sample_composite(const common::LargeVector<float>& composite, std::int64_t right,
                       const ViewGeometry& geometry);

/// The emphasis weight of a super-voxel (see Emphasis) with the given voxel-index origin and
/// side, about `fovea` (voxel coordinates), for a view.
double emphasis_weight(const Emphasis& e, const ViewFrame& frame, const common::Vec3& spacing,
                       const common::FoveaPoint<3>& fovea, const common::Position3& origin,
                       std::int64_t side);

/// The emphasis of a world view (any direction): the same weight as emphasis_weight, with
/// "near" meaning the super-voxel's centre lies before the fovea along the view direction and
/// distances measured in world mm through the affine's linear part.
struct EmphasisField {
    Emphasis emphasis;
    std::array<double, 9> linear{1, 0, 0, 0, 1, 0, 0, 0, 1};  ///< mm per grid unit, row-major
    common::Vec3 direction{1, 0, 0};                          ///< unit, world
    common::FoveaPoint<3> fovea{};                            ///< grid coordinates (γ)
    double weight(const common::Position3& origin, std::int64_t side) const;
};

/// True when a super-voxel (origin, side) lies before the fovea along the view: its centre
/// is before γ on the view axis. Such super-voxels form a prefix of every column.
inline bool is_near(const ViewFrame& frame, const common::FoveaPoint<3>& fovea,
                    const common::Position3& origin, std::int64_t side) {
    const double centre = double(origin[frame.axis]) + 0.5 * double(side);
    return frame.sign > 0 ? centre < fovea[frame.axis] : centre > fovea[frame.axis];
}

}  // namespace fovea::client
