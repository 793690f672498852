// fovea-view's picking (client/app/view/picking.hpp) on Frames composed as the render thread
// composes them (frame.hpp), without a window: for every canvas pixel of every layout, in both
// slice conventions, what it picks is checked against the straightforward mapping written
// here from the definitions — the pane from Slicer's four-up, the slice pixel from the
// centred nearest fit, then the slice pixel's world position on the volume's world box and
// the voxel holding it through the affine's inverse; for the 3-D pane the picture pixel, whose
// voxel must lie on that pixel's ray. And the canvas shows, at each pixel, the picture pixel
// it picks: what is drawn and what is picked agree.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "client/app/player.hpp"
#include "client/app/composition.hpp"
#include "client/app/view/picking.hpp"
#include "client/render/world_view.hpp"
#include "common/wavelet/wavelet_volume.hpp"
#include "proto/node_codec.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::client::view::detail {
namespace {

using common::Position3;
using common::Vec3;

// A 12 × 10 × 8 volume stored neither in RAS order nor with one spacing: i runs to −x (2 mm),
// j to +z (1 mm), k to +y (4 mm), so every slice takes its axes from the affine, one axis
// reversed, and the slices are stretched to square pixels. The spacings differ by powers of
// two, so no stretched pixel's centre falls on a voxel boundary (where "nearest" would be a
// tie either way may break).
const common::Dims3 dims{12, 10, 8};
const std::array<double, 12> affine_m{-2, 0, 0, 30, 0, 0, 4, -7, 0, 1, 0, 4};

// An Opened for `wv` as the server would send it (the approximation only: enough for slices
// and a picture).
proto::Opened opened_for(const common::WaveletVolume<std::int32_t>& wv) {
    const auto& h = wv.header();
    proto::Opened o;
    o.dims = h.layout.dims();
    o.padded = h.layout.padded();
    o.levels = static_cast<std::uint8_t>(h.layout.levels());
    o.spacing = {2, 1, 4};
    o.affine = h.affine.m;
    o.type = h.type;
    o.coefficients = proto::CoefficientType::i32;
    o.value_min = 0;
    o.value_max = 255;
    o.approximation = proto::encode_coefficients<std::int32_t>(wv.approximation());
    return o;
}

// A Player as the render thread holds one: Open sent, Opened received.
Player open_player(SliceConvention convention, const Position3& fovea) {
    common::Volume v = test::random_volume(dims, common::ScalarType::u8, 7);
    common::Affine a;
    a.m = affine_m;
    v.set_affine(a);
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
    PlayerOptions options;
    options.out_dir = ".";
    options.write_frames = false;
    options.slice_convention = convention;
    options.render.size = 40;
    Player player(options);
    proto::Open open;
    open.dataset = "test";
    open.fovea = {proto::FoveaKind::voxel, {double(fovea[0]), double(fovea[1]), double(fovea[2])}};
    player.feed({0, true, open, 0});
    player.feed({1, false, opened_for(wv), 0});
    return player;
}

struct Expected {
    enum class Kind { nothing, slice_margin, slice_voxel, volume_pixel } kind = Kind::nothing;
    SlicePlane plane = SlicePlane::axial;
    Position3 voxel{};
    std::pair<int, int> pixel{0, 0};
};

// The world directions (RAS) of a slice's right and up (slices.hpp's table), and its normal.
struct Directions {
    Vec3 right, up, normal;
};
Directions directions(SlicePlane plane, SliceConvention convention) {
    const double r = convention == SliceConvention::radiological ? -1 : 1;
    switch (plane) {
        case SlicePlane::axial:
            return {{r, 0, 0}, {0, 1, 0}, {0, 0, 1}};
        case SlicePlane::coronal:
            return {{r, 0, 0}, {0, 0, 1}, {0, 1, 0}};
        case SlicePlane::sagittal:
            break;
    }
    return {{0, -1, 0}, {0, 0, 1}, {1, 0, 0}};
}

double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// A voxel's side along world direction d (an axis; the affine is a permutation with flips).
double step_along(const common::Affine& affine, const Vec3& d) {
    double step = 0;
    for (int j = 0; j < 3; ++j)
        step = std::max(step, std::abs(dot({affine.m[j], affine.m[4 + j], affine.m[8 + j]}, d)));
    return step;
}

// The world box of the voxels' cubes (the affine maps voxel centres), along direction d.
std::pair<double, double> extent_along(const common::Affine& affine, const Vec3& d) {
    double lo = INFINITY, hi = -INFINITY;
    for (int corner = 0; corner < 8; ++corner) {
        const Vec3 g{corner & 1 ? dims[0] - 0.5 : -0.5, corner & 2 ? dims[1] - 0.5 : -0.5,
                     corner & 4 ? dims[2] - 0.5 : -0.5};
        const double t = dot(affine.apply(g), d);
        lo = std::min(lo, t);
        hi = std::max(hi, t);
    }
    return {lo, hi};
}

// What slice pane pixel (cx, cy) of `pane` shows, straight from the definitions: the slice
// picture has one square pixel per finer in-plane spacing across the world box, is scaled by the
// largest factor that shows it whole, centred in whole pixels and sampled nearest; its pixel
// centre lies on the plane through the fovea's voxel centre, and the voxel there is the one
// whose centre is nearest along each axis.
Expected slice_expected(const Rect& pane, SlicePlane plane, SliceConvention convention,
                        const Position3& fovea, int cx, int cy) {
    const common::Affine affine{affine_m};
    const Directions d = directions(plane, convention);
    const auto [r_lo, r_hi] = extent_along(affine, d.right);
    const auto [u_lo, u_hi] = extent_along(affine, d.up);
    const double finest = std::min(step_along(affine, d.right), step_along(affine, d.up));
    const int w = int(std::lround((r_hi - r_lo) / finest));
    const int h = int(std::lround((u_hi - u_lo) / finest));
    const double scale = std::min(double(pane.w) / w, double(pane.h) / h);
    const int shown_w = int(std::ceil(w * scale - 1e-9)),
              shown_h = int(std::ceil(h * scale - 1e-9));
    const int x0 = pane.x + (pane.w - shown_w) / 2, y0 = pane.y + (pane.h - shown_h) / 2;
    Expected e;
    e.plane = plane;
    if (cx < x0 || cy < y0 || cx >= x0 + shown_w || cy >= y0 + shown_h) {
        e.kind = Expected::Kind::slice_margin;
        return e;
    }
    const int c = std::min(w - 1, int((cx - x0 + 0.5) / scale));
    const int r = std::min(h - 1, int((cy - y0 + 0.5) / scale));
    const double t_right = r_lo + (c + 0.5) / w * (r_hi - r_lo);
    const double t_up = u_hi - (r + 0.5) / h * (u_hi - u_lo);  // row 0 on top
    const Vec3 centre = affine.apply({double(fovea[0]), double(fovea[1]), double(fovea[2])});
    const double t_normal = dot(centre, d.normal);
    Vec3 world{};
    for (int k = 0; k < 3; ++k)
        world[k] = t_right * d.right[k] + t_up * d.up[k] + t_normal * d.normal[k];
    const auto g = affine.apply_inverse(world);
    EXPECT_TRUE(g);
    e.kind = Expected::Kind::slice_voxel;
    for (int k = 0; k < 3; ++k)
        e.voxel[k] =
            std::clamp<std::int64_t>(std::int64_t(std::floor((*g)[k] + 0.5)), 0, dims[k] - 1);
    return e;
}

// Slicer's four-up on a side × side canvas, and one pane filling it otherwise.
struct PaneDef {
    bool volume;
    SlicePlane plane;
    Rect rect;
};
std::vector<PaneDef> panes_of(Layout layout, int side) {
    const int a = side / 2;
    switch (layout) {
        case Layout::four_up:
            return {{false, SlicePlane::axial, {0, 0, a, a}},
                    {true, SlicePlane::axial, {a, 0, side - a, a}},
                    {false, SlicePlane::sagittal, {0, a, a, side - a}},
                    {false, SlicePlane::coronal, {a, a, side - a, side - a}}};
        case Layout::axial:
            return {{false, SlicePlane::axial, {0, 0, side, side}}};
        case Layout::coronal:
            return {{false, SlicePlane::coronal, {0, 0, side, side}}};
        case Layout::sagittal:
            return {{false, SlicePlane::sagittal, {0, 0, side, side}}};
        case Layout::volume:
            break;
    }
    return {{true, SlicePlane::axial, {0, 0, side, side}}};
}

// The distance from a grid point to the centre ray of pixel (px, py).
double distance_to_ray(const Camera& camera, int px, int py, const Vec3& point) {
    const Vec3 o = camera.ray_origin(px + 0.5, py + 0.5);
    const Vec3& e = camera.ray_direction();
    const Vec3 d{point[0] - o[0], point[1] - o[1], point[2] - o[2]};
    const double t = dot(d, e) / dot(e, e);
    const Vec3 q{d[0] - t * e[0], d[1] - t * e[1], d[2] - t * e[2]};
    return std::sqrt(dot(q, q));
}

TEST(ViewPicking, EveryCanvasPixelPicksWhatTheStraightforwardMappingSays) {
    const Position3 fovea{3, 6, 2};
    for (const SliceConvention convention :
         {SliceConvention::radiological, SliceConvention::neurological}) {
        Player player = open_player(convention, fovea);
        for (const Layout layout :
             {Layout::volume, Layout::four_up, Layout::axial, Layout::coronal, Layout::sagittal}) {
            // An odd side: the four-up's right and bottom panes get the odd pixel.
            const int side = 57;
            RenderSettings wanted = player.options().render;
            wanted.view = parse_world_view("az=30,el=20");
            const auto frame = compose(player, layout, side, wanted);
            ASSERT_TRUE(frame);
            const std::string where =
                to_string(layout) +
                (convention == SliceConvention::radiological ? " radiological" : " neurological");
            int volume_pixels = 0, voxels = 0, margins = 0, rays = 0;
            // What is drawn where a pixel picks: the canvas shows the picked picture pixel.
            const std::vector<std::uint8_t> picture = to_rgb8(frame->image);
            const auto drawn = [&](int cx, int cy, int k) {
                return frame->canvas.rgb[3 * (std::size_t(cy) * frame->canvas.width + cx) + k];
            };
            for (int cy = -2; cy < frame->canvas.height + 2; ++cy) {
                for (int cx = -2; cx < frame->canvas.width + 2; ++cx) {
                    Expected e;  // nothing, unless a pane holds the pixel
                    for (const PaneDef& p : panes_of(layout, side)) {
                        Rect r = p.rect;
                        if (layout == Layout::volume)  // the canvas is the picture itself
                            r = {0, 0, frame->image.width, frame->image.height};
                        if (!r.contains(cx, cy)) continue;
                        if (!p.volume) {
                            e = slice_expected(r, p.plane, convention, fovea, cx, cy);
                            continue;
                        }
                        // The 3-D picture is rendered at the pane's size, centred in it.
                        const int x0 = r.x + (r.w - frame->image.width) / 2;
                        const int y0 = r.y + (r.h - frame->image.height) / 2;
                        if (cx >= x0 && cy >= y0 && cx < x0 + frame->image.width &&
                            cy < y0 + frame->image.height) {
                            e.kind = Expected::Kind::volume_pixel;
                            e.pixel = {cx - x0, cy - y0};
                        }
                    }
                    const CanvasPick got = pick_at(*frame, cx, cy);
                    const std::string at =
                        where + " at " + std::to_string(cx) + "," + std::to_string(cy);
                    switch (e.kind) {
                        case Expected::Kind::nothing:
                            EXPECT_EQ(got.kind, CanvasPick::Kind::nothing) << at;
                            break;
                        case Expected::Kind::slice_margin:
                            ++margins;
                            ASSERT_EQ(got.kind, CanvasPick::Kind::slice) << at;
                            EXPECT_EQ(got.slice->pane.plane, e.plane) << at;
                            EXPECT_FALSE(got.voxel) << at;
                            break;
                        case Expected::Kind::slice_voxel:
                            ++voxels;
                            ASSERT_EQ(got.kind, CanvasPick::Kind::slice) << at;
                            EXPECT_EQ(got.slice->pane.plane, e.plane) << at;
                            ASSERT_TRUE(got.voxel) << at;
                            EXPECT_EQ(*got.voxel, e.voxel) << at;
                            {
                                const SliceImage slice = player.slice_now(e.plane).image;
                                const auto [c, r] = *got.slice_pixel;
                                EXPECT_EQ(drawn(cx, cy, 0),
                                          slice.gray[std::size_t(r) * slice.width + c])
                                    << at;
                            }
                            break;
                        case Expected::Kind::volume_pixel: {
                            ++volume_pixels;
                            ASSERT_EQ(got.kind, CanvasPick::Kind::volume_pixel) << at;
                            EXPECT_EQ(got.pixel, e.pixel) << at;
                            for (int k = 0; k < 3; ++k)
                                EXPECT_EQ(
                                    drawn(cx, cy, k),
                                    picture[3 * (std::size_t(e.pixel.second) * frame->image.width +
                                                 e.pixel.first) +
                                            k])
                                    << at;
                            // The voxel the render thread then picks lies on that pixel's ray,
                            // in the camera of the pane's size.
                            if ((cx + cy) % 5 != 0) break;
                            const auto voxel =
                                pick_voxel(player.store(), *player.baked_tf(), frame->render,
                                           player.fovea(), e.pixel.first, e.pixel.second);
                            if (!voxel) break;
                            ++rays;
                            const Camera camera(dims, common::Affine{affine_m}, wanted.view,
                                                frame->render.size);
                            const Vec3 c{(*voxel)[0] + 0.5, (*voxel)[1] + 0.5, (*voxel)[2] + 0.5};
                            EXPECT_LE(distance_to_ray(camera, e.pixel.first, e.pixel.second, c),
                                      std::sqrt(3.0) / 2 + 1e-9)
                                << at;
                            break;
                        }
                    }
                }
            }
            const bool has_volume = layout == Layout::volume || layout == Layout::four_up;
            const bool has_slices = layout != Layout::volume;
            EXPECT_EQ(volume_pixels > 0, has_volume) << where;
            EXPECT_EQ(rays > 0, has_volume) << where << ": some 3-D pixel picks a voxel";
            EXPECT_EQ(voxels > 0, has_slices) << where;
            EXPECT_EQ(margins > 0, has_slices) << where << ": the slices are not square";
            if (layout == Layout::four_up) {
                EXPECT_EQ(frame->render.size, side / 2) << "the 3-D pane's size";
            }
        }
    }
}

TEST(ViewPicking, TheConventionsMirrorTheSliceRightToLeft) {
    // The same canvas pixel in radiological and neurological axial slices: the same row, the
    // index along x (i) mirrored across the volume.
    const Position3 fovea{3, 6, 2};
    Player radiological = open_player(SliceConvention::radiological, fovea);
    Player neurological = open_player(SliceConvention::neurological, fovea);
    const auto a = compose(radiological, Layout::axial, 64, radiological.options().render);
    const auto b = compose(neurological, Layout::axial, 64, neurological.options().render);
    int compared = 0;
    for (int cy = 0; cy < 64; ++cy) {
        for (int cx = 0; cx < 64; ++cx) {
            const CanvasPick p = pick_at(*a, cx, cy), q = pick_at(*b, cx, cy);
            ASSERT_EQ(p.voxel.has_value(), q.voxel.has_value());
            if (!p.voxel) continue;
            ++compared;
            EXPECT_EQ((*p.voxel)[0], dims[0] - 1 - (*q.voxel)[0]) << cx << "," << cy;
            EXPECT_EQ((*p.voxel)[1], fovea[1]) << "an axial slice keeps the fovea's j (its z)";
            EXPECT_EQ((*q.voxel)[1], fovea[1]);
            EXPECT_EQ((*p.voxel)[2], (*q.voxel)[2]);
        }
    }
    EXPECT_GT(compared, 64 * 16);
}

}  // namespace
}  // namespace fovea::client::view::detail
