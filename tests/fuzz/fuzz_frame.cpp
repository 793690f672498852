// The frame parser and every message decoder behind it, as a peer's bytes reach them: the
// input is split into chunks of the sizes its first bytes give (as TCP would), fed to a
// FrameDecoder, and each frame it yields is decoded as its message.
#include "proto/wire.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace fovea;
    fuzz::InputReader in(data, size);
    const auto chunk = std::size_t(in.take<std::uint8_t>()) + 1;
    proto::FrameDecoder decoder;
    while (!in.done()) {
        decoder.feed(in.bytes(chunk));
        proto::Frame frame;
        proto::DecodeStatus status;
        while ((status = decoder.next(frame)) == proto::DecodeStatus::ok) {
            proto::Message message;
            std::string why;
            proto::decode_message(frame, message, &why);
        }
        if (status != proto::DecodeStatus::need_more) break;
    }
    return 0;
}
