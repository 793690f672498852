// Annotations over a finished picture (client/render/annotations.hpp) and the orientation
// letters shared with fovea-view (client/render/orientation.hpp): the colour bar's pixels are
// the transfer function's colours at the values they stand for, the scale bar's length follows
// the camera's pixel size, the letters name the patient's sides, the crosshair sits on the
// fovea's pixel, and an empty annotation leaves the picture alone.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "client/render/annotations.hpp"
#include "client/render/orientation.hpp"
#include "client/render/slices.hpp"
#include "client/render/world_view.hpp"
#include "common/util/errors.hpp"

namespace fovea::client {
namespace {

Image uniform(int w, int h, float v) {
    Image image(w, h);
    std::fill(image.rgb.begin(), image.rgb.end(), v);
    return image;
}

bool is(const float* p, const std::array<float, 3>& c) {
    return p[0] == c[0] && p[1] == c[1] && p[2] == c[2];
}

EdgeLetters letters_of(std::string_view view) { return edge_letters(parse_world_view(view)); }

TEST(Orientation, NamedViewsShowThePatientsSides) {
    // From the patient's left (looking toward +x, head up) the face is on the viewer's left.
    EXPECT_EQ(letters_of("left"), (EdgeLetters{'P', 'A', 'S', 'I'}));
    EXPECT_EQ(letters_of("right"), (EdgeLetters{'A', 'P', 'S', 'I'}));
    // Facing the patient, their left is on the viewer's right.
    EXPECT_EQ(letters_of("anterior"), (EdgeLetters{'L', 'R', 'S', 'I'}));
    EXPECT_EQ(letters_of("posterior"), (EdgeLetters{'R', 'L', 'S', 'I'}));
    // From above, face up on the screen: the patient's right is on the viewer's right.
    EXPECT_EQ(letters_of("superior"), (EdgeLetters{'R', 'L', 'A', 'P'}));
    EXPECT_EQ(letters_of("inferior"), (EdgeLetters{'L', 'R', 'A', 'P'}));
}

TEST(Orientation, ObliqueViewsTakeTheNearestAxis) {
    // az = 30: screen right (sin 30, −cos 30, 0) is mostly posterior.
    EXPECT_EQ(letters_of("az=30,el=20"), (EdgeLetters{'P', 'A', 'S', 'I'}));
    // az = 60: right (0.87, −0.5, 0) is mostly the patient's right.
    EXPECT_EQ(letters_of("az=60,el=20"), (EdgeLetters{'R', 'L', 'S', 'I'}));
    // Looking steeply up at el = 80, up (−sin E cos A, −sin E sin A, cos E) is mostly −y.
    EXPECT_EQ(letters_of("az=60,el=80"), (EdgeLetters{'R', 'L', 'P', 'A'}));
    // A roll of 90° turns the letters a quarter: the new up is the old right (L, anterior).
    EXPECT_EQ(letters_of("az=-90,el=0,roll=90").top, 'L');
}

EdgeLetters slice_letters(const common::Affine& a, SlicePlane plane, SliceConvention c) {
    return edge_letters(slice_axes(a, plane, c), a);
}

TEST(Orientation, SlicesFollowTheConvention) {
    using enum SlicePlane;
    const common::Affine identity;
    // Index x stored reversed (a flipped template) and a sagittally stored file (index x runs
    // superior, y anterior, z left) show the same letters as the identity.
    common::Affine flipped, stored_sagittally;
    flipped.m = {-1, 0, 0, 90, 0, 1, 0, 0, 0, 0, 1, 0};
    stored_sagittally.m = {0, 0, -1, 0, 0, 1, 0, 0, 1, 0, 0, 0};
    for (const common::Affine& a : {identity, flipped, stored_sagittally}) {
        EXPECT_EQ(slice_letters(a, axial, SliceConvention::radiological),
                  (EdgeLetters{'L', 'R', 'A', 'P'}));
        EXPECT_EQ(slice_letters(a, axial, SliceConvention::neurological),
                  (EdgeLetters{'R', 'L', 'A', 'P'}));
        EXPECT_EQ(slice_letters(a, coronal, SliceConvention::radiological),
                  (EdgeLetters{'L', 'R', 'S', 'I'}));
        EXPECT_EQ(slice_letters(a, coronal, SliceConvention::neurological),
                  (EdgeLetters{'R', 'L', 'S', 'I'}));
        // Anterior on the left of a sagittal slice either way.
        EXPECT_EQ(slice_letters(a, sagittal, SliceConvention::radiological),
                  (EdgeLetters{'P', 'A', 'S', 'I'}));
        EXPECT_EQ(slice_letters(a, sagittal, SliceConvention::neurological),
                  (EdgeLetters{'P', 'A', 'S', 'I'}));
    }
    // Turned 60° about z: index x runs mostly anterior, index y mostly left; the slice takes
    // them for up and right, and its letters say what they show.
    const double c = std::cos(std::numbers::pi / 3), s = std::sin(std::numbers::pi / 3);
    common::Affine turned;
    turned.m = {c, -s, 0, 0, s, c, 0, 0, 0, 0, 1, 0};
    const SliceAxes axes = slice_axes(turned, axial, SliceConvention::radiological);
    EXPECT_EQ(axes.up_axis, 0);
    EXPECT_EQ(axes.right_axis, 1);
    EXPECT_EQ(edge_letters(axes, turned), (EdgeLetters{'L', 'R', 'A', 'P'}));
}

class ColourBar : public ::testing::TestWithParam<TfRange> {};

TEST_P(ColourBar, PixelsAreTheBakedColoursAtTheValuesTheyStandFor) {
    const TfRange range = GetParam();
    const TransferFunction tf = TransferFunction::preset("hot", 0, 255, 1);
    const BakedTransferFunction baked(tf, 0, 255, true);
    Image image = uniform(320, 256, 0.5f);
    Annotations a;
    a.colour_bar = Annotations::ColourBar{&baked, range, std::nullopt, std::nullopt};
    annotate(image, a);
    const PixelRect bar = annotation_layout(image.width, image.height).colour_bar;
    ASSERT_GE(bar.height, 40);
    for (int row = 0; row < bar.height; ++row) {
        // Row centres run linearly from hi at the bar's top edge to lo at its bottom edge;
        // the integer table takes the nearest value, halves up, clamped to the data's range.
        const double v = range.hi - (row + 0.5) * (range.hi - range.lo) / bar.height;
        const TfSample want = tf.evaluate(std::clamp(std::floor(v + 0.5), 0.0, 255.0));
        for (int x = bar.x; x < bar.x + bar.width; ++x) {
            const float* p = image.pixel(x, bar.y + row);
            ASSERT_NEAR(p[0], want.r, 1e-6) << "row " << row << " value " << v;
            ASSERT_NEAR(p[1], want.g, 1e-6) << "row " << row;
            ASSERT_NEAR(p[2], want.b, 1e-6) << "row " << row;
        }
    }
    // Hot runs from black to white: the top is brighter than the bottom, and the bar is
    // framed in black.
    EXPECT_GT(image.pixel(bar.x, bar.y)[0] + image.pixel(bar.x, bar.y)[2],
              image.pixel(bar.x, bar.y + bar.height - 1)[0] +
                  image.pixel(bar.x, bar.y + bar.height - 1)[2]);
    EXPECT_TRUE(is(image.pixel(bar.x - 1, bar.y + 3), {0, 0, 0}));
    EXPECT_TRUE(is(image.pixel(bar.x + bar.width, bar.y + 3), {0, 0, 0}));
}

INSTANTIATE_TEST_SUITE_P(Ranges, ColourBar,
                         ::testing::Values(TfRange{0, 255}, TfRange{40, 120}, TfRange{-50, 300}));

// The length in pixels of the white run starting at the scale bar's left end.
int white_run(const Image& image, const AnnotationLayout& l) {
    const int y = l.scale_bar.y + l.scale_bar.height / 2;
    int n = 0;
    while (l.scale_bar.x + n < image.width && is(image.pixel(l.scale_bar.x + n, y), {1, 1, 1})) ++n;
    return n;
}

TEST(ScaleBar, ItsLengthIsTheMillimetresOverThePixelSizeAtTwoZooms) {
    const common::Dims3 dims{181, 217, 181};
    common::Affine affine;  // 1 mm voxels
    int previous = 0;
    double previous_mm = 0;
    for (const double zoom : {1.0, 2.5}) {
        WorldView view = parse_world_view("anterior");
        view.zoom = zoom;
        const Camera camera(dims, affine, view, 400);
        // The anterior view spans 181 mm across 400 · (181 / 181) pixels, over the zoom.
        EXPECT_NEAR(camera.pixel_mm_x(), 181.0 / camera.width() / zoom, 1e-9);
        Image image = uniform(camera.width(), camera.height(), 0.0f);
        Annotations a;
        a.pixel_mm = camera.pixel_mm_x();
        annotate(image, a);
        const AnnotationLayout l = annotation_layout(image.width, image.height);
        const ScaleBar bar = scale_bar(a.pixel_mm, l.scale_bar.width);
        const int drawn = white_run(image, l);
        EXPECT_NEAR(drawn, bar.mm / camera.pixel_mm_x(), 1.0) << "zoom " << zoom;
        EXPECT_LE(drawn, l.scale_bar.width);
        // A round length: 1, 2 or 5 times a power of ten, and not shorter than needed.
        const double mantissa = bar.mm / std::pow(10.0, std::floor(std::log10(bar.mm)));
        EXPECT_TRUE(std::abs(mantissa - 1) < 1e-9 || std::abs(mantissa - 2) < 1e-9 ||
                    std::abs(mantissa - 5) < 1e-9)
            << bar.mm;
        EXPECT_GT(drawn * 2.5 + 1, l.scale_bar.width) << "the next round length would fit";
        if (previous > 0) {
            // Zoomed in, the same millimetres take zoom times the pixels.
            EXPECT_NEAR(drawn / bar.mm, 2.5 * previous / previous_mm,
                        2.5 / previous_mm + 1 / bar.mm);
        }
        previous = drawn;
        previous_mm = bar.mm;
    }
}

TEST(ScaleBar, RefusesAPixelSizeThatIsNotALength) {
    EXPECT_THROW(scale_bar(0, 100), common::UsageError);
    EXPECT_THROW(scale_bar(std::nan(""), 100), common::UsageError);
    EXPECT_THROW(scale_bar(1, 0), common::UsageError);
    EXPECT_EQ(scale_bar(0.5, 100).mm, 50);
    EXPECT_EQ(scale_bar(0.5, 100).px, 100);
    EXPECT_EQ(scale_bar(0.37, 100).mm, 20);
    EXPECT_EQ(scale_bar(0.37, 100).px, 54);
}

TEST(Crosshair, CentresOnThePixelHoldingTheFovea) {
    const common::Dims3 dims{60, 70, 50};
    common::Affine affine;
    affine.m = {1.5, 0, 0, -40, 0, 1, 0, -30, 0, 0, 2, -20};
    for (const char* name : {"left", "superior", "az=35,el=25"}) {
        const Camera camera(dims, affine, parse_world_view(name), 256);
        const common::Vec3 fovea{21.5, 40.5, 12.5};
        const common::Vec3 at = camera.project(fovea);
        Image image = uniform(camera.width(), camera.height(), 0.2f);
        Annotations a;
        a.crosshair = std::array<double, 2>{at[0], at[1]};
        annotate(image, a);
        // The crosshair's pixels lie on one row and one column, symmetric about their crossing.
        long sx = 0, sy = 0, n = 0;
        int row = -1, column = -1;
        for (int y = 0; y < image.height; ++y) {
            for (int x = 0; x < image.width; ++x) {
                if (!is(image.pixel(x, y), crosshair_colour)) continue;
                sx += x;
                sy += y;
                ++n;
            }
        }
        ASSERT_GT(n, 8) << name;
        column = int(sx / n);
        row = int(sy / n);
        EXPECT_EQ(sx % n, 0);
        EXPECT_EQ(sy % n, 0);
        EXPECT_EQ(column, int(std::floor(at[0]))) << name;
        EXPECT_EQ(row, int(std::floor(at[1]))) << name;
        // The fovea's own pixel stays visible (a gap at the centre).
        EXPECT_FALSE(is(image.pixel(column, row), crosshair_colour));
        // An independent check of the projection: the centre ray of that pixel passes within
        // a pixel of the fovea.
        const common::Vec3 o = camera.ray_origin(column + 0.5, row + 0.5);
        const common::Vec3 e = camera.ray_direction();
        const double t = at[2];
        const double d = std::hypot((o[0] + t * e[0] - fovea[0]) * 1.5, o[1] + t * e[1] - fovea[1],
                                    (o[2] + t * e[2] - fovea[2]) * 2);
        EXPECT_LT(d, 1.5 * std::max(camera.pixel_mm_x(), camera.pixel_mm_y())) << name;
    }
}

TEST(Crosshair, OutsideThePictureDrawsNothing) {
    Image image = uniform(64, 48, 0.2f);
    const Image before = image;
    Annotations a;
    a.crosshair = std::array<double, 2>{-3, 20};
    annotate(image, a);
    EXPECT_EQ(image, before);
    a.crosshair = std::array<double, 2>{10, 48};
    annotate(image, a);
    EXPECT_EQ(image, before);
}

TEST(Annotations, NothingAskedLeavesThePictureBitForBit) {
    Image image(97, 61);
    for (std::size_t i = 0; i < image.rgb.size(); ++i) image.rgb[i] = float(i % 251) / 250.f;
    const Image before = image;
    annotate(image, Annotations{});
    EXPECT_EQ(image, before);
}

// Counts pixels of a window that are darker than `below` and brighter than `above`.
std::pair<int, int> dark_and_bright(const Image& image, int x0, int y0, int x1, int y1, float below,
                                    float above) {
    int dark = 0, bright = 0;
    for (int y = std::max(0, y0); y < std::min(image.height, y1); ++y) {
        for (int x = std::max(0, x0); x < std::min(image.width, x1); ++x) {
            const float v = image.pixel(x, y)[1];
            dark += v < below;
            bright += v > above;
        }
    }
    return {dark, bright};
}

TEST(Annotations, TextReadsOnWhiteAndOnBlack) {
    for (const float background : {0.0f, 1.0f}) {
        Image image = uniform(256, 256, background);
        Annotations a;
        a.letters = EdgeLetters{'P', 'A', 'S', 'I'};
        a.text = stream_figures_text(3, 1200, 5000, 12345, 6789, false);
        annotate(image, a);
        const AnnotationLayout l = annotation_layout(256, 256);
        const int f = l.font_px;
        // Each letter and the figures line have both a light fill and a dark outline or box.
        const std::array<std::array<int, 4>, 5> windows{{
            {256 - 3 * f, 128 - f, 256, 128 + f},  // right
            {0, 128 - f, 3 * f, 128 + f},          // left
            {128 - f, 0, 128 + f, 5 * f},          // top
            {128 - f, 256 - 3 * f, 128 + f, 256},  // bottom
            {0, 0, 200, 3 * f},                    // figures
        }};
        for (const auto& w : windows) {
            const auto [dark, bright] = dark_and_bright(image, w[0], w[1], w[2], w[3], 0.2f, 0.8f);
            EXPECT_GT(dark, 3) << "background " << background << " at " << w[0] << "," << w[1];
            EXPECT_GT(bright, 3) << "background " << background << " at " << w[0] << "," << w[1];
        }
    }
}

TEST(Annotations, TheFiguresLineSaysRateNodesAndBytes) {
    EXPECT_EQ(stream_figures_text(6, 1234, 5000, 2500000, 1200000, false),
              "rate 6 \xc2\xb7 1234 / 5000 nodes \xc2\xb7 2.5 MB received \xc2\xb7 1.2 MB held");
    EXPECT_EQ(stream_figures_text(9, 5000, 5000, 999, 12000, true),
              "rate 9 (complete) \xc2\xb7 5000 / 5000 nodes \xc2\xb7 999 B received \xc2\xb7 12 kB "
              "held");
}

TEST(SliceSampling, PixelOfIsTheInverseOfVoxelAndPixelsHaveTheFinestSpacing) {
    common::Affine affine;
    affine.m = {-1, 0, 0, 60, 0, 1.2, 0, -70, 0, 0, 2.5, -20};
    const common::Dims3 dims{40, 30, 20};
    const common::Vec3 spacing{1, 1.2, 2.5};
    for (const SlicePlane plane : {SlicePlane::axial, SlicePlane::coronal, SlicePlane::sagittal}) {
        for (const SliceConvention c :
             {SliceConvention::radiological, SliceConvention::neurological}) {
            const SliceSampling s = slice_sampling(dims, spacing, affine, plane, c, {10, 12, 7});
            for (int r = 0; r < s.height; ++r) {
                for (int col = 0; col < s.width; ++col) {
                    const common::Position3 v = s.voxel(col, r);
                    const auto xy = s.pixel_of(v);
                    // The voxel's centre falls in a pixel that shows that voxel.
                    EXPECT_EQ(s.voxel(int(std::floor(xy[0])), int(std::floor(xy[1]))), v)
                        << to_string(plane) << " " << col << "," << r;
                }
            }
            EXPECT_NEAR(s.pixel_mm(spacing), plane == SlicePlane::sagittal ? 1.2 : 1.0, 0.05)
                << to_string(plane);
        }
    }
}

}  // namespace
}  // namespace fovea::client
