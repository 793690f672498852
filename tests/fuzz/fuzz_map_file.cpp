// The GeoJSON and TopoJSON readers on arbitrary file contents (the first byte picks which).
#include "common/geo/map_data.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace fovea;
    fuzz::InputReader in(data, size);
    const bool topo = in.take<std::uint8_t>() & 1;
    const auto path = fuzz::write_temp(in.rest(), topo ? ".topojson" : ".geojson");
    try {
        if (topo)
            common::geo::read_topojson(path);
        else
            common::geo::read_geojson(path);
    } catch (const std::exception&) {
    }
    return 0;
}
