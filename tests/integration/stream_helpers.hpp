#pragma once
// Driving a real fovea-server from tests: hello, open, stream to Done, with the arrival order.

#include <gtest/gtest.h>

#include <functional>

#include "client/net/connection.hpp"
#include "client/store/coefficient_store.hpp"
#include "proto/node_codec.hpp"
#include "proto/node_stream_codec.hpp"

namespace fovea::test {

using namespace std::chrono_literals;

inline std::unique_ptr<client::Connection> connect_and_hello(std::uint16_t port,
                                                             const std::string& token = "") {
    auto c = client::Connection::connect("127.0.0.1", port, 5s);
    c->send(proto::make_hello("test", token));
    return c;
}

using client::expect_message;

struct StreamResult {
    client::CoefficientStore store;
    std::vector<common::NodeKey> order;  // arrival order
    proto::Done done;
    std::size_t batches = 0;
    std::size_t modelled_batches = 0;  // batches in the modelled encoding (PROTOCOL.md §4.5)
};

/// Opens `dataset` and receives until Done. `on_batch(i, connection)` runs after each batch.
inline StreamResult stream_dataset(
    client::Connection& c, const proto::Open& open,
    const std::function<void(std::size_t, client::Connection&)>& on_batch = {}) {
    StreamResult r;
    proto::NodeStreamDecoder stream;  // the second, independent decoding's stream state
    expect_message<proto::Welcome>(c);
    c.send(open);
    r.store.open(expect_message<proto::Opened>(c));
    while (true) {
        proto::Message m = c.receive(60s);
        if (auto* done = std::get_if<proto::Done>(&m)) {
            r.done = *done;
            break;
        }
        if (auto* e = std::get_if<proto::Error>(&m)) {
            throw client::NetError("server error: " + e->sentence, e->code);
        }
        auto& batch = std::get<proto::NodeBatch>(m);
        r.store.apply(batch);
        // Keys in arrival order, decoded again independently of the store.
        r.store.visit([&](auto approximation, const auto&, const auto&) {
            using C = std::decay_t<decltype(approximation[0])>;
            proto::NodeBlock<C> block;
            const auto& layout = r.store.header().layout;
            if (proto::is_modelled(batch.encoding)) {
                ++r.modelled_batches;
                EXPECT_EQ(stream.decode<C>(batch.payload, batch.node_count, layout,
                                           batch.quantization_step, block),
                          proto::DecodeStatus::ok);
            } else {
                EXPECT_EQ(proto::decode_node_block<C>(batch.payload, batch.node_count, layout,
                                                      batch.quantization_step, block),
                          proto::DecodeStatus::ok);
            }
            r.order.insert(r.order.end(), block.keys.begin(), block.keys.end());
        });
        if (on_batch) on_batch(r.batches, c);
        ++r.batches;
    }
    return r;
}

/// Exact for integer volumes; within 1e-5 of the value range for f32, whose lifting rounds.
inline ::testing::AssertionResult volumes_match(const common::Volume& got,
                                                const common::Volume& want) {
    if (got.dims() != want.dims() || got.type() != want.type()) {
        return ::testing::AssertionFailure() << "dims or type differ";
    }
    if (want.type() != common::ScalarType::f32) {
        if (got == want) return ::testing::AssertionSuccess();
        return ::testing::AssertionFailure() << "samples differ";
    }
    const auto [lo, hi] = want.value_range();
    const auto a = got.samples<float>();
    const auto b = want.samples<float>();
    double worst = 0;
    for (std::size_t i = 0; i < a.size(); ++i)
        worst = std::max(worst, double(std::abs(a[i] - b[i])));
    if (worst <= 1e-5 * (hi - lo)) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << "max error " << worst << " over range " << hi - lo;
}

inline proto::Open open_request(const std::string& dataset, common::Position3 voxel,
                                double stop_rate = 0) {
    proto::Open o;
    o.dataset = dataset;
    o.fovea = {proto::FoveaKind::voxel, {double(voxel[0]), double(voxel[1]), double(voxel[2])}};
    o.stop_rate = stop_rate;
    return o;
}

}  // namespace fovea::test
