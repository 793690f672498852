// The recording reader (PROTOCOL.md §5) over arbitrary file contents, each record's frame
// decoded as its message, as `fovea-client replay` does.
#include "proto/recording.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace fovea;
    proto::RecordingReader reader({data, size});
    proto::RecordedFrame record;
    std::uint16_t version = proto::protocol_version;
    while (reader.next(record)) {
        if (record.kind != proto::RecordKind::frame) continue;
        proto::Message message;
        if (proto::decode_message(record.frame, message, nullptr, version) !=
            proto::DecodeStatus::ok) {
            continue;
        }
        // A version-1/2 session's recording reads in its layouts.
        if (const auto* w = std::get_if<proto::Welcome>(&message)) version = w->version;
    }
    reader.stop_reason();
    return 0;
}
