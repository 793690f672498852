// fovea-client --annotate run as a process against a real fovea-server on ch2: the annotated
// frames carry the transfer function's colours in the colour bar and the crosshair on the
// projected fovea, differ from the plain frames only where annotations are drawn, and the
// slices get theirs too.

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "client/io/image_io.hpp"
#include "client/render/annotations.hpp"
#include "client/render/slices.hpp"
#include "client/render/transfer_function.hpp"
#include "client/render/world_view.hpp"
#include "common/volume/volume_io.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::test {
namespace {

namespace fs = std::filesystem;

int run_client(const std::string& args, const fs::path& err) {
    const std::string cmd =
        std::string(FOVEA_CLIENT_PATH) + " " + args + " </dev/null >/dev/null 2>" + err.string();
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::array<int, 3> rgb8_at(const std::vector<std::uint8_t>& rgb, int width, int x, int y) {
    const std::size_t i = 3 * (std::size_t(y) * width + x);
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
}

int to8(float v) { return int(std::lround(std::clamp(v, 0.f, 1.f) * 255)); }

// The centre of the pixels of the crosshair's colour (8-bit), or {-1, -1} without any.
std::array<double, 2> crosshair_centre(const std::vector<std::uint8_t>& rgb, int width,
                                       int height) {
    const std::array<int, 3> c{to8(client::crosshair_colour[0]), to8(client::crosshair_colour[1]),
                               to8(client::crosshair_colour[2])};
    double sx = 0, sy = 0, n = 0;
    for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
            if (rgb8_at(rgb, width, x, y) != c) continue;
            sx += x;
            sy += y;
            ++n;
        }
    }
    if (n == 0) return {-1, -1};
    return {sx / n, sy / n};
}

TEST(AnnotatedClient, FramesAndSlicesCarryTheirContextAgainstARealServer) {
    TempDir data;
    fs::create_symlink(require_dataset("ch2.nii.gz"), data / "ch2.nii.gz");
    ServerProcess server(FOVEA_SERVER_PATH, {"--data", data.path().string()});
    TempDir tmp;
    const std::string common = "--server 127.0.0.1:" + std::to_string(server.port()) +
                               " --dataset ch2 --fovea 60,120,90 --view anterior --size 256"
                               " --until rate=8 --window 120 --level 60 --slices --quiet";
    ASSERT_EQ(run_client(common + " --out " + (tmp / "plain").string(), tmp / "err1"), 0)
        << slurp(tmp / "err1");
    ASSERT_EQ(run_client(common + " --annotate --every 5ms --out " + (tmp / "a").string() +
                             " --record " + (tmp / "a.fvs").string(),
                         tmp / "err2"),
              0)
        << slurp(tmp / "err2");
    // A replay annotates alike: the figures line counts the recorded bytes.
    ASSERT_EQ(run_client("replay " + (tmp / "a.fvs").string() +
                             " --view anterior --size 256 --window 120 --level 60 --slices"
                             " --annotate --every 5ms --out " +
                             (tmp / "r").string(),
                         tmp / "err3"),
              0)
        << slurp(tmp / "err3");
    for (const char* f : {"final.png", "slice_axial_final.png", "slice_sagittal_final.png"})
        EXPECT_EQ(slurp(tmp / "a" / f), slurp(tmp / "r" / f)) << f;

    const client::Image plain = client::read_image(tmp / "plain" / "final.png");
    const client::Image annotated = client::read_image(tmp / "a" / "final.png");
    ASSERT_EQ(plain.width, annotated.width);
    ASSERT_EQ(plain.height, annotated.height);
    const int w = plain.width, h = plain.height;
    const auto p8 = client::to_rgb8(plain), a8 = client::to_rgb8(annotated);
    EXPECT_NE(p8, a8);

    // The colour bar: mri-brain laid over the window [0, 120] of ch2's values 0 … 254.
    const client::AnnotationLayout l = client::annotation_layout(w, h);
    const client::TransferFunction tf = client::TransferFunction::preset("mri-brain", 0, 120, 1);
    for (int row = 0; row < l.colour_bar.height; ++row) {
        const double v = 120 - (row + 0.5) * 120 / l.colour_bar.height;
        const client::TfSample want = tf.evaluate(std::floor(v + 0.5));
        EXPECT_EQ(rgb8_at(a8, w, l.colour_bar.x + 1, l.colour_bar.y + row),
                  (std::array<int, 3>{to8(want.r), to8(want.g), to8(want.b)}))
            << "row " << row << " value " << v;
    }

    // The crosshair on the fovea voxel's centre projected by the view's camera.
    const common::Volume ch2 = common::load_volume(require_dataset("ch2.nii.gz").string());
    const client::Camera camera(ch2.dims(), ch2.affine(), client::parse_world_view("anterior"),
                                256);
    const common::Vec3 at = camera.project({60.5, 120.5, 90.5});
    const auto centre = crosshair_centre(a8, w, h);
    EXPECT_EQ(centre[0], std::floor(at[0]));
    EXPECT_EQ(centre[1], std::floor(at[1]));
    // The patient's left (world x < 0 here) is on the viewer's right from the front.
    EXPECT_GT(centre[0], w / 2);

    // Away from what is drawn, the annotated picture is the plain one byte for byte.
    const int f = l.font_px, arm = client::crosshair_arm(l) + 2;
    const auto drawn = [&](int x, int y) {
        const bool top_band = y < l.margin + 6 * f;  // figures line and the top letter
        const bool side_letters = std::abs(y - h / 2) <= 2 * f && (x < 3 * f || x >= w - 3 * f);
        const bool bottom_letter = y >= h - 3 * f && std::abs(x - w / 2) <= f;
        const bool scale = x <= l.scale_bar.x + l.scale_bar.width + 1 && y >= l.scale_bar.y - 2 * f;
        const bool colour_bar = x >= l.colour_bar.x - 12 * f && y >= l.colour_bar.y - 3 * f;
        const bool cross = std::abs(x - int(at[0])) <= arm && std::abs(y - int(at[1])) <= arm;
        return top_band || side_letters || bottom_letter || scale || colour_bar || cross;
    };
    int compared = 0;
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            if (drawn(x, y)) continue;
            ASSERT_EQ(rgb8_at(a8, w, x, y), rgb8_at(p8, w, x, y)) << x << "," << y;
            ++compared;
        }
    }
    EXPECT_GT(compared, w * h / 3);

    // Every frame of the annotated run is annotated (a crosshair in each).
    int frames = 0;
    for (const auto& e : fs::directory_iterator(tmp / "a")) {
        const std::string name = e.path().filename().string();
        if (name.rfind("frame_", 0) != 0) continue;
        const client::Image frame = client::read_image(e.path());
        EXPECT_EQ(crosshair_centre(client::to_rgb8(frame), frame.width, frame.height), centre)
            << name;
        ++frames;
    }
    EXPECT_GE(frames, 1);

    // The axial slice: the crosshair where the slice shows the fovea's voxel.
    const client::SliceSampling axial =
        client::slice_sampling(ch2.dims(), ch2.spacing(), ch2.affine(), client::SlicePlane::axial,
                               client::SliceConvention::radiological, {60, 120, 90});
    const client::Image slice = client::read_image(tmp / "a" / "slice_axial_final.png");
    const client::Image plain_slice = client::read_image(tmp / "plain" / "slice_axial_final.png");
    ASSERT_EQ(slice.width, axial.width);
    EXPECT_NE(client::to_rgb8(slice), client::to_rgb8(plain_slice));
    const auto slice_centre = crosshair_centre(client::to_rgb8(slice), slice.width, slice.height);
    const common::Position3 shown = axial.voxel(int(slice_centre[0]), int(slice_centre[1]));
    EXPECT_EQ(shown[0], 60);
    EXPECT_EQ(shown[1], 120);
    // Radiological: the patient's left, where the fovea lies, is on the right of the slice.
    EXPECT_GT(slice_centre[0], slice.width / 2);
}

}  // namespace
}  // namespace fovea::test
