// CoefficientStore (issues 4 and 9): the header a client works with, from Opened.

#include <gtest/gtest.h>

#include "client/render/render_view.hpp"
#include "client/store/coefficient_store.hpp"
#include "proto/node_codec.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::client {
namespace {

// An Opened for `v` as the server would send it, with the given spacing field.
proto::Opened opened_for(const common::WaveletVolume<std::int32_t>& wv,
                         const common::Vec3& spacing_field) {
    const auto& h = wv.header();
    proto::Opened o;
    o.dims = h.layout.dims();
    o.padded = h.layout.padded();
    o.levels = static_cast<std::uint8_t>(h.layout.levels());
    o.spacing = spacing_field;
    o.affine = h.affine.m;
    o.type = h.type;
    o.coefficients = proto::CoefficientType::i32;
    o.value_min = 0;
    o.value_max = 255;
    o.approximation = proto::encode_coefficients<std::int32_t>(wv.approximation());
    return o;
}

TEST(CoefficientStore, TakesItsSpacingFromTheAffineSoOnAndOffAxisViewsAgree) {
    // pixdim says 1 mm, the sform says 2 × 1.5 × 3 mm: the sform is the world.
    common::Volume v = test::random_volume({12, 10, 8}, common::ScalarType::u8, 5);
    common::Affine a;
    a.m = {2, 0, 0, -10, 0, 1.5, 0, 4, 0, 0, 3, 1};
    v.set_affine(a);
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
    CoefficientStore store;
    store.open(opened_for(wv, {1, 1, 1}));
    EXPECT_EQ(store.header().spacing, (common::Vec3{2, 1.5, 3}));

    // Thick rays (index-axis path) and the exact caster then draw the same picture.
    const BakedTransferFunction tf(TransferFunction::preset("mri-brain", 0, 255, 1.5), 0, 255,
                                   true);
    RenderSettings s;
    s.view = parse_world_view("left");
    s.size = 24;
    store.visit([&](auto approximation, const auto& nodes, const auto& octree) {
        using C = std::decay_t<decltype(approximation[0])>;
        const auto gamma = common::fovea_from_voxel({6, 5, 4});
        const Image thick = render_view<C>(store.header(), approximation, nodes, octree, tf, s,
                                           RendererKind::thick, gamma);
        const Image exact = render_view<C>(store.header(), approximation, nodes, octree, tf, s,
                                           RendererKind::exact, gamma);
        ASSERT_EQ(thick.rgb.size(), exact.rgb.size());
        for (std::size_t i = 0; i < thick.rgb.size(); ++i) {
            EXPECT_NEAR(thick.rgb[i], exact.rgb[i], 2.5e-7) << i;
        }
        // A frame loop's buffers (no column image; the last picture's buffer reused) change
        // nothing, on the first frame or a later one.
        FrameBuffers buffers;
        for (int frame = 0; frame < 2; ++frame) {
            Image framed = render_view<C>(store.header(), approximation, nodes, octree, tf, s,
                                          RendererKind::thick, gamma, nullptr, &buffers);
            EXPECT_EQ(framed, thick) << frame;
            buffers.spare = std::move(framed);
        }
    });
}

TEST(CoefficientStore, KeepsTheSpacingFieldWhenTheAffineIsDegenerate) {
    const auto v = test::random_volume({8, 8, 8}, common::ScalarType::u8, 6);
    auto wv = common::WaveletVolume<std::int32_t>::forward(v);
    proto::Opened o = opened_for(wv, {0.5, 0.75, 2});
    o.affine = {0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 3};
    CoefficientStore store;
    store.open(o);
    EXPECT_EQ(store.header().spacing, (common::Vec3{0.5, 0.75, 2}));
}

}  // namespace
}  // namespace fovea::client
