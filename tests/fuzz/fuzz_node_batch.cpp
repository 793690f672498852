// NodeBatch payloads (PROTOCOL.md §4.1) and the approximation block of Opened (§4.2): the input
// gives the layout (dims, levels), the expected count, the coefficient type and lossy step,
// then the payload.
#include <cmath>

#include "proto/node_codec.hpp"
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
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace fovea;
    fuzz::InputReader in(data, size);
    const common::Dims3 dims{1 + in.take<std::uint8_t>(), 1 + in.take<std::uint8_t>(),
                             1 + in.take<std::uint8_t>()};
    const int levels = in.take<std::uint8_t>() % 8;
    const std::uint32_t count = in.take<std::uint16_t>();
    const std::uint8_t flags = in.take<std::uint8_t>();
    const double step = flags & 2 ? 0.5 + (flags >> 2) : 0.0;
    common::WaveletLayout layout;
    try {
        layout = common::WaveletLayout(dims, levels);
    } catch (const std::exception&) {
        return 0;
    }
    const auto payload = in.rest();
    if (flags & 1)
        decode<float>(payload, count, layout, step);
    else
        decode<std::int32_t>(payload, count, layout, step);
    return 0;
}
