// Every message decoder on payloads the frame layer would pass (its checksum is no obstacle
// here): the first two bytes pick the message type, the rest is the payload, decoded in every
// protocol version.
#include "proto/wire.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace fovea;
    fuzz::InputReader in(data, size);
    const auto type = in.take<std::uint16_t>();
    if (!proto::is_known_message_type(type)) return 0;
    proto::Frame frame;
    frame.type = proto::MessageType(type);
    const auto payload = in.rest();
    frame.payload.assign(payload.begin(), payload.end());
    // Each version's layouts (Opened and DatasetList differ from version 3, PROTOCOL.md §7.2).
    for (std::uint16_t version = proto::min_protocol_version; version <= proto::protocol_version;
         ++version) {
        proto::Message message;
        std::string why;
        if (proto::decode_message(frame, message, &why, version) == proto::DecodeStatus::ok) {
            // What decodes must encode again (the decoders accept nothing the encoders cannot
            // say).
            std::vector<std::uint8_t> out;
            proto::append_message(out, message, version);
        }
    }
    return 0;
}
