// World-frame views (issue 9, DESIGN.md §4 "View geometry"): the parser and the camera, the
// pinned vectors of an independent face-cutting renderer (flipped and rotated affines, named,
// az/el and roll views), the index-axis path against the exact oblique one, and a file against
// its flipped-storage twin.

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "client/render/render_view.hpp"
#include "common/util/errors.hpp"
#include "common/volume/phantom.hpp"
#include "tests/client/oblique_fixtures.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::client {
namespace {

using common::Affine;
using common::Vec3;
using common::Volume;

void expect_vec(const Vec3& a, const Vec3& b, double tol, const std::string& what) {
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[i], b[i], tol) << what << " [" << i << "]";
}

TEST(WorldView, NamedViewsLookInFromThatSideOfThePatient) {
    // RAS: the eye on the patient's left (−x) looks toward +x; up is superior (+z).
    expect_vec(parse_world_view("left").direction, {1, 0, 0}, 0, "left");
    expect_vec(parse_world_view("right").direction, {-1, 0, 0}, 0, "right");
    expect_vec(parse_world_view("posterior").direction, {0, 1, 0}, 0, "posterior");
    expect_vec(parse_world_view("anterior").direction, {0, -1, 0}, 0, "anterior");
    expect_vec(parse_world_view("superior").direction, {0, 0, -1}, 0, "superior");
    expect_vec(parse_world_view("inferior").direction, {0, 0, 1}, 0, "inferior");
    for (const char* n : {"left", "right", "posterior", "anterior"}) {
        expect_vec(parse_world_view(n).up, {0, 0, 1}, 0, n);
    }
    expect_vec(parse_world_view("superior").up, {0, 1, 0}, 0, "superior");
    expect_vec(parse_world_view("inferior").up, {0, 1, 0}, 0, "inferior");
    // The axis names are world axes with the az/el convention.
    EXPECT_EQ(parse_world_view("+x").direction, parse_world_view("az=0,el=0").direction);
    expect_vec(parse_world_view("+y").direction, parse_world_view("az=90,el=0").direction, 1e-15,
               "+y");
    expect_vec(parse_world_view("-z").up, {0, 1, 0}, 0, "-z up");
}

TEST(WorldView, AzimuthElevationAndRollFollowTheNormativeFormulas) {
    const WorldView v = parse_world_view("az=30,el=20,roll=10");
    const double d2r = M_PI / 180;
    expect_vec(v.direction,
               {std::cos(20 * d2r) * std::cos(30 * d2r), std::cos(20 * d2r) * std::sin(30 * d2r),
                std::sin(20 * d2r)},
               1e-15, "direction");
    // Without roll, up is the part of +z perpendicular to d; roll turns it about d toward right.
    const WorldView flat = parse_world_view("az=30,el=20");
    EXPECT_NEAR(
        flat.up[0] * v.direction[0] + flat.up[1] * v.direction[1] + flat.up[2] * v.direction[2], 0,
        1e-15);
    EXPECT_GT(flat.up[2], 0.9);
    const double cos_roll = v.up[0] * flat.up[0] + v.up[1] * flat.up[1] + v.up[2] * flat.up[2];
    EXPECT_NEAR(cos_roll, std::cos(10 * d2r), 1e-14);
    // The angles come back from the vectors.
    const WorldView back = view_from_vectors(v.direction, v.up);
    EXPECT_NEAR(back.az_deg, 30, 1e-12);
    EXPECT_NEAR(back.el_deg, 20, 1e-12);
    EXPECT_NEAR(back.roll_deg, 10, 1e-12);
    // At the pole up is +y turned by roll.
    expect_vec(parse_world_view("az=0,el=90").up, {0, 1, 0}, 1e-15, "pole");
}

TEST(WorldView, RejectsMalformedViewsNamingTheText) {
    for (const char* bad : {"x+", "az=10", "el=5", "az=a,el=0", "az=0,el=100", "az=0,el=0,tilt=3",
                            "az=0,az=1,el=0", ""}) {
        try {
            parse_world_view(bad);
            ADD_FAILURE() << "accepted '" << bad << "'";
        } catch (const common::UsageError& e) {
            EXPECT_NE(std::string(e.what()).find("--view"), std::string::npos) << e.what();
        }
    }
}

TEST(Camera, ProjectInvertsTheRayOfAPixel) {
    Affine a;
    a.m = {1.7320508075688774, -0.75, 0, -3, 1, 1.299038105676658, 0, 5, 0, 0, 3, 0};
    const Camera cam({9, 7, 5}, a, parse_world_view("az=-120,el=-35,roll=10"), 24);
    const Vec3& e = cam.ray_direction();
    for (double t : {0.0, 3.5}) {
        const Vec3 o = cam.ray_origin(4.25, 17.5);
        const Vec3 p = cam.project({o[0] + t * e[0], o[1] + t * e[1], o[2] + t * e[2]});
        expect_vec(p, {4.25, 17.5, t}, 1e-12, "project");
    }
    EXPECT_FALSE(cam.index_axis());
}

TEST(Camera, RecognisesIndexAxisViewsUnderFlipsAndPermutations) {
    Affine flipped;  // x stored reversed, y and z swapped
    flipped.m = {-2, 0, 0, 10, 0, 0, 1.5, -4, 0, 3, 0, 7};
    const auto left = Camera({9, 7, 5}, flipped, parse_world_view("left"), 0).index_axis();
    ASSERT_TRUE(left);
    EXPECT_EQ(left->axis, 0);
    EXPECT_EQ(left->sign, -1);
    const auto sup = Camera({9, 7, 5}, flipped, parse_world_view("superior"), 0).index_axis();
    ASSERT_TRUE(sup);
    EXPECT_EQ(sup->axis, 1);  // world z is index y
    EXPECT_EQ(sup->sign, -1);
    EXPECT_FALSE(Camera({9, 7, 5}, flipped, parse_world_view("az=30,el=0"), 0).index_axis());
}

// ---- the pinned vectors of shared/vectors/world-views-small.json ----

struct VectorCase {
    Affine affine;
    std::string view;
    int size = 0, width = 0, height = 0;
    std::vector<float> rgb;  // rows top first
};

struct Vectors {
    Volume volume;
    TransferFunction tf{"none", {{0, 0, 0, 0}}, {{0, 0}}, 1};
    std::vector<VectorCase> cases;
};

Vectors load_vectors() {
    // Copied from ../shared/vectors so the repository's tests stand alone.
    const auto path = test::test_data_dir() / "world-views-small.json";
    std::ifstream in(path);
    EXPECT_TRUE(in) << path;
    const auto j = nlohmann::json::parse(in);
    Vectors v;
    const auto& xyz = j["volume_xyz"];
    const common::Dims3 dims{std::int64_t(xyz.size()), std::int64_t(xyz[0].size()),
                             std::int64_t(xyz[0][0].size())};
    const auto& tf = j["tf"][0];
    std::vector<ColorPoint> colors;
    const auto& rgbp = tf["RGBPoints"];
    for (std::size_t i = 0; i + 3 < rgbp.size(); i += 4) {
        colors.push_back({rgbp[i], rgbp[i + 1], rgbp[i + 2], rgbp[i + 3]});
    }
    std::vector<OpacityPoint> opacities;
    const auto& pts = tf["Points"];
    for (std::size_t i = 0; i + 3 < pts.size(); i += 4) {
        opacities.push_back({pts[i], pts[i + 1], pts[i + 2], pts[i + 3]});
    }
    bool first = true;
    for (const auto& c : j["cases"]) {
        VectorCase vc;
        const auto& m = c["affine_4x4"];
        for (int r = 0; r < 3; ++r)
            for (int k = 0; k < 4; ++k) vc.affine.m[4 * r + k] = m[r][k];
        vc.view = c["view"];
        vc.size = c["size"];
        vc.width = c["width"];
        vc.height = c["height"];
        for (const auto& row : c["rgb_rows_top_first"])
            for (const auto& px : row)
                for (int k = 0; k < 3; ++k) vc.rgb.push_back(px[k]);
        if (first) {
            Vec3 spacing{};
            for (int k = 0; k < 3; ++k) {
                spacing[k] = std::hypot(vc.affine.m[k], vc.affine.m[4 + k], vc.affine.m[8 + k]);
            }
            v.volume = Volume(dims, common::ScalarType::u8, spacing);
            for (std::int64_t x = 0; x < dims[0]; ++x)
                for (std::int64_t y = 0; y < dims[1]; ++y)
                    for (std::int64_t z = 0; z < dims[2]; ++z)
                        v.volume.samples<std::uint8_t>()[v.volume.index(x, y, z)] =
                            std::uint8_t(int(xyz[x][y][z]));
            first = false;
        }
        v.cases.push_back(std::move(vc));
    }
    const double unit =
        std::min({v.volume.spacing()[0], v.volume.spacing()[1], v.volume.spacing()[2]});
    v.tf = TransferFunction("vectors", colors, opacities, unit);
    return v;
}

TEST(WorldView, MatchesTheIndependentFaceCuttingRendererOnFlippedAndRotatedAffines) {
    Vectors vec = load_vectors();
    ASSERT_EQ(vec.cases.size(), 10u);
    const BakedTransferFunction tf(vec.tf, 0, 255, true);
    for (const auto& c : vec.cases) {
        Volume v = vec.volume;
        v.set_affine(c.affine);
        // The complete stream: every node held, the volume exact.
        const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
        const auto held = test::hold_rate_set(wv, {4, 3, 2}, INFINITY);
        RenderSettings settings;
        settings.view = parse_world_view(c.view);
        settings.size = c.size;
        const auto gamma = common::fovea_from_voxel({4, 3, 2});
        for (RendererKind kind :
             {RendererKind::exact, RendererKind::straightforward, RendererKind::thick}) {
            RenderStats stats;
            const Image image =
                render_view<std::int32_t>(held.header, held.approximation, held.nodes, held.octree,
                                          tf, settings, kind, gamma, &stats);
            const std::string where = c.view + " " + to_string(kind);
            ASSERT_EQ(image.width, c.width) << where;
            ASSERT_EQ(image.height, c.height) << where;
            double worst = 0;
            std::size_t worst_at = 0;
            for (std::size_t i = 0; i < c.rgb.size(); ++i) {
                const double diff = std::abs(image.rgb[i] - c.rgb[i]);
                if (diff > worst) {
                    worst = diff;
                    worst_at = i / 3;
                }
            }
            // Float pixels against 1e-9 references: two float ulps. The adaptive lattice
            // (thick off-axis) interpolates where corners agree to 1/255.
            const bool interpolates = kind == RendererKind::thick && stats.oblique;
            EXPECT_LE(worst, interpolates ? 2.0 / 255 : 2.5e-7)
                << where << " at pixel (" << worst_at % c.width << ", " << worst_at / c.width
                << ") of " << c.width << "x" << c.height;
        }
    }
}

TEST(WorldView, IndexAxisViewsTakeTheThickRayPathAndObliqueOnesDoNot) {
    Vectors vec = load_vectors();
    const BakedTransferFunction tf(vec.tf, 0, 255, true);
    const std::pair<int, bool> expect[] = {{0, false}, {1, false}, {2, false}, {3, true},
                                           {4, true},  {5, true},  {6, true},  {7, false},
                                           {8, true},  {9, true}};
    for (const auto& [index, oblique] : expect) {
        const auto& c = vec.cases[static_cast<std::size_t>(index)];
        Volume v = vec.volume;
        v.set_affine(c.affine);
        const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
        const auto held = test::hold_rate_set(wv, {4, 3, 2}, 2);
        RenderSettings settings;
        settings.view = parse_world_view(c.view);
        RenderStats stats;
        render_view<std::int32_t>(held.header, held.approximation, held.nodes, held.octree, tf,
                                  settings, RendererKind::thick,
                                  common::fovea_from_voxel({4, 3, 2}), &stats);
        EXPECT_EQ(stats.oblique, oblique) << c.view << " on case " << index;
    }
}

void expect_twin_pictures_equal(const Volume& v, const common::Position3& fovea, int size,
                                const std::string& what) {
    const Volume twin = test::flipped_x_twin(v);
    const common::Position3 twin_fovea{v.dims()[0] - 1 - fovea[0], fovea[1], fovea[2]};
    const auto [lo, hi] = v.value_range();
    const BakedTransferFunction tf(TransferFunction::preset("mri-brain", lo, hi, 1), lo, hi, true);
    const auto held =
        test::hold_rate_set(common::WaveletVolume<std::int32_t>::forward(v), fovea, INFINITY);
    const auto held_twin = test::hold_rate_set(common::WaveletVolume<std::int32_t>::forward(twin),
                                               twin_fovea, INFINITY);
    for (const char* view : {"left", "anterior", "superior", "az=30,el=20", "az=-120,el=-35"}) {
        for (RendererKind kind : {RendererKind::thick, RendererKind::exact}) {
            RenderSettings s;
            s.view = parse_world_view(view);
            s.size = size;
            const Image a =
                render_view<std::int32_t>(held.header, held.approximation, held.nodes, held.octree,
                                          tf, s, kind, common::fovea_from_voxel(fovea));
            const Image b = render_view<std::int32_t>(held_twin.header, held_twin.approximation,
                                                      held_twin.nodes, held_twin.octree, tf, s,
                                                      kind, common::fovea_from_voxel(twin_fovea));
            ASSERT_EQ(a.width, b.width);
            ASSERT_EQ(a.height, b.height);
            double worst = 0, brightest = 0;
            for (std::size_t i = 0; i < a.rgb.size(); ++i) {
                worst = std::max(worst, double(std::abs(a.rgb[i] - b.rgb[i])));
                brightest = std::max(brightest, double(a.rgb[i]));
            }
            EXPECT_LE(worst, 2.5e-7) << what << " " << view << " " << to_string(kind);
            EXPECT_GT(brightest, 0.05) << what << " " << view << ": blank";
        }
    }
}

TEST(WorldView, AFileAndItsFlippedStorageTwinGiveTheSamePictures) {
    Volume v = common::make_phantom(common::parse_phantom_spec("phantom:shepp-logan:40"));
    // A bright block on one side, so a mirrored picture could not pass for the right one.
    auto s = v.samples<std::uint8_t>();
    for (std::int64_t z = 8; z < 14; ++z)
        for (std::int64_t y = 6; y < 30; ++y)
            for (std::int64_t x = 3; x < 9; ++x) s[v.index(x, y, z)] = 255;
    expect_twin_pictures_equal(v, {12, 20, 22}, 64, "shepp-logan 40");
}

}  // namespace
}  // namespace fovea::client
