// What a hostile server can make a client do: a sequence of messages, each `u16 type, u32
// length, payload` (no frame checksum to stand in the way), decoded and applied to the
// client's stores exactly as the Player applies them — Opened and NodeBatch to the
// coefficient store (and its octree), MapOpened and TileBatch to the map store, then the map
// assembled. Any exception is a refusal, which is fine; a crash or a sanitizer report is not.
#include "client/map/map_store.hpp"
#include "client/store/coefficient_store.hpp"
#include "proto/wire.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace fovea;
    fuzz::InputReader in(data, size);
    client::CoefficientStore store;
    client::map::MapStore map;
    std::uint16_t version = proto::protocol_version;
    try {
        while (!in.done()) {
            const auto type = in.take<std::uint16_t>();
            const auto length = in.take<std::uint32_t>();
            const auto payload = in.bytes(length);
            if (!proto::is_known_message_type(type)) continue;
            proto::Frame frame{proto::MessageType(type), {payload.begin(), payload.end()}};
            proto::Message message;
            if (proto::decode_message(frame, message, nullptr, version) != proto::DecodeStatus::ok)
                continue;
            // Later messages in the Welcome's layouts, as the client's connection reads them.
            if (const auto* w = std::get_if<proto::Welcome>(&message)) version = w->version;
            if (const auto* m = std::get_if<proto::Opened>(&message)) {
                store.open(*m);
            } else if (const auto* m = std::get_if<proto::NodeBatch>(&message)) {
                if (store.is_open()) store.apply(*m);
            } else if (const auto* m = std::get_if<proto::MapOpened>(&message)) {
                map.open(*m);
            } else if (const auto* m = std::get_if<proto::TileBatch>(&message)) {
                if (map.is_open()) map.apply(*m);
            }
        }
        if (map.is_open()) map.assemble();
    } catch (const std::exception&) {
    }
    return 0;
}
