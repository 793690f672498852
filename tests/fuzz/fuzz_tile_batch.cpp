// Map payloads (PROTOCOL.md §4.4–4.5): a topology block, then tile blocks decoded against it;
// the input's first bytes give the pyramid (zooms, units per tile), the tile count and the
// split between the two blocks.
#include "proto/map_codec.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace fovea;
    fuzz::InputReader in(data, size);
    const int zooms = 1 + in.take<std::uint8_t>() % 16;
    const std::int64_t units = std::int64_t{16} << (in.take<std::uint8_t>() % 16);
    const std::uint32_t count = in.take<std::uint16_t>();
    const std::size_t topology_bytes = in.take<std::uint16_t>();
    proto::MapTopology topology;
    std::string why;
    if (proto::decode_map_topology(in.bytes(topology_bytes), topology, &why) !=
        proto::DecodeStatus::ok) {
        return 0;
    }
    std::vector<proto::TileContent> tiles;
    proto::decode_tiles(in.rest(), count, topology, zooms, units << (zooms - 1), tiles, &why);
    return 0;
}
