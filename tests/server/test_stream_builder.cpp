// StreamBuilder without sockets (issue 10): the frames of one Open, SetFovea and SetLimits
// coalesced to one application per frame, and what a re-aim costs counted in scheduler work.

#include <gtest/gtest.h>

#include <algorithm>

#include "common/foveal/fovea.hpp"
#include "common/volume/phantom.hpp"
#include "common/wavelet/wavelet_volume.hpp"
#include "proto/node_codec.hpp"
#include "proto/wire.hpp"
#include "server/stream_builder.hpp"

namespace fovea::server {
namespace {

const Clock::time_point t0 = Clock::time_point{} + std::chrono::seconds(1000);

std::shared_ptr<const ServedVolume> phantom(int side) {
    const auto volume = common::make_phantom(
        common::parse_phantom_spec("phantom:shepp-logan:" + std::to_string(side)));
    return ServedVolume::from_transform(common::forward_transform(volume, 3), volume.value_range(),
                                        CacheKey{});
}

proto::Message decode(const std::vector<std::uint8_t>& bytes) {
    proto::FrameDecoder decoder;
    decoder.feed(bytes);
    proto::Frame frame;
    EXPECT_EQ(decoder.next(frame), proto::DecodeStatus::ok);
    proto::Message m;
    EXPECT_EQ(proto::decode_message(frame, m), proto::DecodeStatus::ok);
    return m;
}

TEST(StreamBuilder, StreamsEveryNodeOnceThenDone) {
    const auto volume = phantom(32);
    StreamBuilder b("p", volume, common::fovea_from_voxel({3, 4, 5}), {}, 0, {}, t0);
    std::uint64_t nodes = 0;
    while (true) {
        ASSERT_TRUE(b.has_frame());
        const auto m = decode(b.next_frame(t0));
        if (const auto* done = std::get_if<proto::Done>(&m)) {
            EXPECT_EQ(done->nodes_sent, volume->total_nodes());
            break;
        }
        nodes += std::get<proto::NodeBatch>(m).node_count;
    }
    EXPECT_EQ(nodes, volume->total_nodes());
    EXPECT_FALSE(b.has_frame());
}

TEST(StreamBuilder, AFoveaFloodIsAppliedOncePerFrameWithTheLatestFovea) {
    const auto volume = phantom(64);
    BuildOptions options;
    options.batch_nodes = 64;
    StreamBuilder b("p", volume, common::fovea_from_voxel({3, 3, 3}), {}, 0, options, t0);
    b.next_frame(t0);
    for (int i = 0; i < 1000; ++i) b.set_fovea(common::fovea_from_voxel({i % 64, 60, 60}));
    const auto m = decode(b.next_frame(t0));
    EXPECT_EQ(b.figures().fovea_moves, 1000u);
    EXPECT_EQ(b.figures().fovea_applied, 1u);
    // The batch starts shell 1 about the last fovea asked, (999 % 64, 60, 60) = (39, 60, 60),
    // so it holds the level-0 node whose block (8 voxels a side) holds that voxel.
    const auto& batch = std::get<proto::NodeBatch>(m);
    EXPECT_EQ(batch.shell, 1u);
    proto::NodeBlock<std::int32_t> block;
    ASSERT_EQ(proto::decode_node_block<std::int32_t>(batch.payload, batch.node_count,
                                                     volume->header().layout, 0, block),
              proto::DecodeStatus::ok);
    const common::NodeKey wanted{0, {39 / 8, 60 / 8, 60 / 8}};
    EXPECT_NE(std::find(block.keys.begin(), block.keys.end(), wanted), block.keys.end());
}

TEST(StreamBuilder, SetLimitsAppliesAtTheNextFrameAndChangesTheBatchSize) {
    const auto volume = phantom(64);
    StreamBuilder b("p", volume, common::fovea_from_voxel({3, 3, 3}), {0, 1.0}, 0, {}, t0);
    while (b.has_frame()) b.next_frame(t0);  // rate 1 streamed, Done sent
    b.set_limits({64'000, 0});
    b.set_limits({640'000, 0});
    EXPECT_EQ(b.batch_nodes(), 4096u);  // nothing applied yet
    ASSERT_TRUE(b.has_frame());
    const auto m = decode(b.next_frame(t0));
    EXPECT_EQ(b.limits_received(), 2u);
    EXPECT_EQ(b.limits_applied(), 1u);
    EXPECT_EQ(b.batch_nodes(), batch_nodes_for(640'000, 4096));
    EXPECT_EQ(b.pacer().rate_bps(), 640'000u);
    EXPECT_LE(std::get<proto::NodeBatch>(m).node_count, b.batch_nodes());
}

TEST(StreamBuilder, AFoveaFloodIsNotAWalkOverWhatWasSent) {
    const auto volume = phantom(128);
    BuildOptions options;
    options.batch_nodes = 256;
    StreamBuilder b("p", volume, common::fovea_from_voxel({64, 64, 64}), {}, 0, options, t0);
    // Most of the volume out first.
    std::uint64_t sent = 0;
    while (sent < volume->total_nodes() * 3 / 4) {
        sent += std::get<proto::NodeBatch>(decode(b.next_frame(t0))).node_count;
    }
    // Then a frame after each of many small moves about the same point: each costs about one
    // shell's surface (the shell in progress is walked again), not a walk over the three
    // quarters already sent, which a re-aim used to examine node by node.
    for (int i = 0; i < 50; ++i) {
        const std::uint64_t work = b.scheduler_work();
        b.set_fovea(common::fovea_from_voxel({64 + i % 2, 64, 64}));
        b.next_frame(t0);
        EXPECT_LT(b.scheduler_work() - work, sent / 4) << "move " << i;
    }
}

}  // namespace
}  // namespace fovea::server
