// NodeBatch payloads (PROTOCOL.md §4.1) and the approximation block of Opened (§4.2): the input
// gives the layout (dims, levels), the expected count, the coefficient type and lossy step,
// then the payload. With flag bit 7, a stream of modelled blocks (§4.6) instead: after the
// layout, records of u16 count, u16 length and that many payload bytes, all through one
// decoder, so the state carried from block to block is attacked too.
#include <cmath>

#include "proto/node_codec.hpp"
#include "proto/node_stream_codec.hpp"
#include "tests/fuzz/fuzz_support.hpp"

namespace {
template <fovea::common::Coefficient C>
void decode(std::span<const std::uint8_t> payload, std::uint32_t count,
            const fovea::common::WaveletLayout& layout, double step) {
    fovea::proto::NodeBlock<C> block;
    std::string why;
    fovea::proto::decode_node_block<C>(payload, count, layout, step, block, &why);
    std::vector<C> values;
    fovea::proto::decode_coefficients<C>(payload, count, values, &why);
}
template <fovea::common::Coefficient C>
void decode_stream(fovea::fuzz::InputReader& in, const fovea::common::WaveletLayout& layout,
                   double step) {
    static fovea::proto::NodeStreamDecoder decoder;  // reset, not rebuilt: 1 MiB of window
    decoder.reset();
    fovea::proto::NodeBlock<C> block;
    std::string why;
    for (int k = 0; k < 8 && !in.done(); ++k) {
        const std::uint32_t count = in.take<std::uint16_t>();
        const std::size_t length = in.take<std::uint16_t>();
        const auto payload = in.bytes(length);
        if (decoder.decode<C>(payload, count, layout, step, block, &why) !=
            fovea::proto::DecodeStatus::ok) {
            return;
        }
    }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace fovea;
    fuzz::InputReader in(data, size);
    const common::Dims3 dims{1 + in.take<std::uint8_t>(), 1 + in.take<std::uint8_t>(),
                             1 + in.take<std::uint8_t>()};
    const int levels = in.take<std::uint8_t>() % 8;
    const std::uint32_t count = in.take<std::uint16_t>();
    const std::uint8_t flags = in.take<std::uint8_t>();
    const double step = flags & 2 ? 0.5 + ((flags >> 2) & 31) : 0.0;
    common::WaveletLayout layout;
    try {
        layout = common::WaveletLayout(dims, levels);
    } catch (const std::exception&) {
        return 0;
    }
    if (flags & 0x80) {
        if (flags & 1)
            decode_stream<float>(in, layout, step);
        else
            decode_stream<std::int32_t>(in, layout, step);
        return 0;
    }
    const auto payload = in.rest();
    if (flags & 1)
        decode<float>(payload, count, layout, step);
    else
        decode<std::int32_t>(payload, count, layout, step);
    return 0;
}
