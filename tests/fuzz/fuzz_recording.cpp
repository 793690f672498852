// The recording reader (PROTOCOL.md §5) over arbitrary file contents, each record's frame
// decoded as its message, as `fovea-client replay` does.
#include "proto/recording.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace fovea;
    proto::RecordingReader reader({data, size});
    proto::RecordedFrame record;
    while (reader.next(record)) {
        if (record.kind != proto::RecordKind::frame) continue;
        proto::Message message;
        proto::decode_message(record.frame, message);
    }
    reader.stop_reason();
    return 0;
}
