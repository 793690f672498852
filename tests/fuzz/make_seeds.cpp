// Writes the fuzz targets' seed corpora (committed under tests/fuzz/corpus/): real messages
// from the committed recordings, a real map stream from a small GeoJSON, small volumes from
// our own writers. Run by scripts/fuzz.sh --seeds; the output is deterministic.
//   make_seeds RECORDINGS_DIR OUT_DIR
#include <zlib.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "common/foveal/fovea.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/volume/phantom.hpp"
#include "common/volume/volume_io.hpp"
#include "common/wavelet/wavelet_volume.hpp"
#include "proto/map_codec.hpp"
#include "proto/node_stream_codec.hpp"
#include "proto/recording.hpp"
#include "server/served_map.hpp"

namespace fs = std::filesystem;
using namespace fovea;
using Bytes = std::vector<std::uint8_t>;

namespace {

void put(const fs::path& dir, const std::string& name, const Bytes& bytes) {
    fs::create_directories(dir);
    std::ofstream(dir / name, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}
template <class T>
void append(Bytes& out, T v) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    out.insert(out.end(), p, p + sizeof(T));
}
void append(Bytes& out, std::span<const std::uint8_t> s) {
    out.insert(out.end(), s.begin(), s.end());
}
Bytes read_all(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), {}};
}
Bytes payload_of(const proto::Message& m, proto::MessageType& type) {
    Bytes frame;
    proto::append_message(frame, m);
    proto::Frame f;
    std::size_t used = 0;
    proto::decode_frame(frame, proto::max_payload_bytes, f, used);
    type = f.type;
    return f.payload;
}
// A stream-target record: u16 type, u32 length, payload.
void append_record(Bytes& out, proto::MessageType type, std::span<const std::uint8_t> payload) {
    append(out, std::uint16_t(type));
    append(out, std::uint32_t(payload.size()));
    append(out, payload);
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: make_seeds RECORDINGS_DIR OUT_DIR\n");
        return 2;
    }
    const fs::path recordings = argv[1], out = argv[2];
    int n = 0;
    for (const char* name : {"ch2-rate6.fvs", "brainsmall-rate10.fvs"}) {
        const Bytes file = read_all(recordings / name);
        const std::string stem = fs::path(name).stem().string();
        put(out / "fuzz_recording", stem,
            Bytes(file.begin(), file.begin() + std::min<std::size_t>(file.size(), 6000)));
        proto::RecordingReader reader(file);
        proto::RecordedFrame r;
        Bytes frames{16}, stream;
        proto::Opened opened;
        int batches = 0;
        std::uint16_t version = proto::protocol_version;
        proto::MessageType type_unused{};
        while (reader.next(r) && batches < 3) {
            Bytes one;
            proto::append_frame(one, r.frame.type, r.frame.payload);
            if (frames.size() + one.size() < 12000)
                append(frames, std::span<const std::uint8_t>(one));
            append_record(stream, r.frame.type, r.frame.payload);
            Bytes message;
            append(message, std::uint16_t(r.frame.type));
            append(message, std::span<const std::uint8_t>(r.frame.payload));
            put(out / "fuzz_message", stem + "-" + std::to_string(n++), message);
            proto::Message m;
            if (proto::decode_message(r.frame, m, nullptr, version) != proto::DecodeStatus::ok)
                continue;
            if (const auto* w = std::get_if<proto::Welcome>(&m)) version = w->version;
            if (const auto* o = std::get_if<proto::Opened>(&m)) {
                opened = *o;
                // The same Opened as a version-3 server sends it, with a display range.
                proto::Opened v3 = *o;
                v3.display = proto::DisplayRange{o->value_min, (o->value_min + o->value_max) / 2};
                Bytes seed;
                append(seed, std::uint16_t(proto::MessageType::opened));
                append(seed, std::span<const std::uint8_t>(payload_of(v3, type_unused)));
                put(out / "fuzz_message", stem + "-opened-v3", seed);
            }
            if (const auto* b = std::get_if<proto::NodeBatch>(&m); b && b->node_count < 65536) {
                ++batches;
                Bytes seed;
                for (int k = 0; k < 3; ++k) append(seed, std::uint8_t(opened.dims[k] - 1));
                append(seed, opened.levels);
                append(seed, std::uint16_t(b->node_count));
                append(seed, std::uint8_t(opened.coefficients == proto::CoefficientType::f32));
                append(seed, std::span<const std::uint8_t>(b->payload));
                put(out / "fuzz_node_batch", stem + "-" + std::to_string(batches), seed);
            }
        }
        put(out / "fuzz_frame", stem, frames);
        put(out / "fuzz_client_stream", stem, stream);
    }
    // Modelled blocks (PROTOCOL.md §4.6) come in streams: a few batches of a phantom's foveal
    // stream, lossless and quantized, as fuzz_node_batch's stream records.
    {
        const auto wv = common::WaveletVolume<std::int32_t>::forward(
            common::make_phantom(common::parse_phantom_spec("phantom:shepp-logan:40")));
        for (double step : {0.0, 2.5}) {
            common::FovealScheduler<3> scheduler(common::volume_level_grid(wv.layout()),
                                                 common::fovea_from_voxel({20, 20, 20}));
            proto::NodeStreamEncoder encoder(wv.layout().levels());
            Bytes seed;
            for (int k = 0; k < 3; ++k) append(seed, std::uint8_t(40 - 1));
            append(seed, std::uint8_t(wv.layout().levels()));
            append(seed, std::uint16_t(0));  // the single-block count, unused in stream mode
            append(seed, std::uint8_t(step > 0 ? 0x80 | 2 | (2 << 2) : 0x80));
            std::vector<common::ScheduledNode<3>> nodes;
            for (int batch = 0; batch < 4 && scheduler.next(nodes, 48 << batch) > 0; ++batch) {
                std::vector<common::NodeKey> keys;
                std::vector<std::int32_t> coefficients;
                for (const auto& n : nodes) {
                    keys.push_back({n.level, n.position});
                    const auto d = wv.node(keys.back());
                    coefficients.insert(coefficients.end(), d.begin(), d.end());
                }
                nodes.clear();
                const Bytes payload = encoder.encode<std::int32_t>(keys, coefficients, step);
                append(seed, std::uint16_t(keys.size()));
                append(seed, std::uint16_t(payload.size()));
                append(seed, std::span<const std::uint8_t>(payload));
            }
            put(out / "fuzz_node_batch", step > 0 ? "modelled-quantized" : "modelled", seed);
        }
    }
    // Every client and server message, once, with ordinary contents.
    const std::vector<proto::Message> messages = {
        proto::Hello{1, 1, "fuzz", ""},
        proto::ListDatasets{},
        proto::Open{},
        proto::SetFovea{},
        proto::Pause{},
        proto::Resume{},
        proto::Close{},
        proto::Done{},
        proto::SetLimits{1000000, 4},
        // Version 3's layout (the display range after value_max).
        proto::DatasetList{{proto::DatasetInfo{"ch2",
                                               proto::DatasetKind::volume,
                                               {181, 217, 181},
                                               common::ScalarType::u8,
                                               {1, 1, 1},
                                               4,
                                               0,
                                               254,
                                               proto::DisplayRange{0, 164}}}},
    };
    for (const auto& m : messages) {
        proto::MessageType type{};
        const Bytes payload = payload_of(m, type);
        Bytes seed;
        append(seed, std::uint16_t(type));
        append(seed, std::span<const std::uint8_t>(payload));
        put(out / "fuzz_message", std::string(proto::message_type_name(type)), seed);
    }

    // A real map stream: two touching squares and a line, through the server's pyramid.
    const fs::path tmp = fs::temp_directory_path() / "fovea-make-seeds";
    fs::create_directories(tmp);
    const std::string geojson = R"({"type":"FeatureCollection","features":[
 {"type":"Feature","id":"a","properties":{"name":"A"},"geometry":{"type":"Polygon","coordinates":[[[-72,41],[-71,41],[-71,42],[-72,42],[-72,41]]]}},
 {"type":"Feature","id":"b","properties":{"name":"B"},"geometry":{"type":"Polygon","coordinates":[[[-71,41],[-70,41],[-70,42],[-71,42],[-71,41]]]}},
 {"type":"Feature","id":"c","properties":{},"geometry":{"type":"LineString","coordinates":[[-72.5,40.5],[-71.5,41.5],[-70.2,41.9]]}}]})";
    std::ofstream(tmp / "squares.geojson") << geojson;
    {
        Bytes seed{0};
        append(seed, std::span<const std::uint8_t>(
                         reinterpret_cast<const std::uint8_t*>(geojson.data()), geojson.size()));
        put(out / "fuzz_map_file", "squares.geojson", seed);
        const std::string topo =
            R"({"type":"Topology","transform":{"scale":[0.001,0.001],"translate":[-72,41]},"objects":{"s":{"type":"GeometryCollection","geometries":[{"type":"Polygon","arcs":[[0,1]],"id":"a"},{"type":"LineString","arcs":[2]}]}},"arcs":[[[0,0],[1000,0],[0,1000]],[[1000,1000],[-1000,0],[0,-1000]],[[0,0],[500,500]]]})";
        Bytes t{1};
        append(t, std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(topo.data()),
                                                topo.size()));
        put(out / "fuzz_map_file", "square.topojson", t);
    }
    const auto map = server::ServedMap::build(tmp / "squares.geojson");
    const proto::MapOpened& mo = map->opened();
    std::vector<proto::TileContent> tiles;
    for (int z = 0; z < mo.zooms && tiles.size() < 8; ++z)
        for (std::int64_t y = 0; y < (std::int64_t{1} << z) && tiles.size() < 8; ++y)
            for (std::int64_t x = 0; x < (std::int64_t{1} << z) && tiles.size() < 8; ++x)
                if (const auto* t = map->tile({z, x, y})) tiles.push_back(*t);
    const Bytes tile_block = proto::encode_tiles(tiles);
    {
        Bytes seed;
        append(seed, std::uint8_t(mo.zooms - 1));
        int shift = 0;
        while ((16u << shift) < mo.units_per_tile) ++shift;
        append(seed, std::uint8_t(shift));
        append(seed, std::uint16_t(tiles.size()));
        append(seed, std::uint16_t(mo.topology.size()));
        append(seed, std::span<const std::uint8_t>(mo.topology));
        append(seed, std::span<const std::uint8_t>(tile_block));
        put(out / "fuzz_tile_batch", "squares", seed);
    }
    {
        Bytes stream;
        proto::MessageType type{};
        Bytes p = payload_of(mo, type);
        append_record(stream, type, p);
        proto::TileBatch batch{1, 1, std::uint32_t(tiles.size()), tile_block};
        p = payload_of(batch, type);
        append_record(stream, type, p);
        put(out / "fuzz_client_stream", "squares-map", stream);
    }

    // Small volumes from our own writers; a .den by its header layout (den_reader.cpp).
    const common::Volume v =
        common::make_phantom(common::parse_phantom_spec("phantom:shepp-logan:6"));
    const std::pair<const char*, std::uint8_t> formats[] = {
        {".nii", 0}, {".nii.gz", 1}, {".nrrd", 2}};
    for (const auto& [ext, selector] : formats) {
        const fs::path p = tmp / (std::string("v") + ext);
        common::write_volume(v, p);
        Bytes seed{selector};
        const Bytes file = read_all(p);
        append(seed, std::span<const std::uint8_t>(file));
        put(out / "fuzz_volume", std::string("shepp-logan-6") + ext, seed);
    }
    {
        Bytes den{3};
        std::int16_t header[29] = {};
        header[0] = 1;
        for (int k = 0; k < 3; ++k) header[25 + k] = 3;
        append(den, std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(header),
                                                  sizeof header));
        append(den, std::int32_t(27));
        for (int i = 0; i < 27; ++i) den.push_back(std::uint8_t(i * 9));
        put(out / "fuzz_volume", "cube-3.den", den);
    }
    // MetaImage headers by hand (no MetaImage writer here): one raw, one zlib-compressed.
    for (const bool compressed : {false, true}) {
        std::string samples;
        for (int i = 0; i < 24; ++i) samples.push_back(static_cast<char>(i * 10));
        if (compressed) {
            uLongf size = compressBound(samples.size());
            std::string packed(size, '\0');
            compress2(reinterpret_cast<Bytef*>(packed.data()), &size,
                      reinterpret_cast<const Bytef*>(samples.data()), samples.size(), 6);
            packed.resize(size);
            samples = packed;
        }
        const std::string text = std::string("ObjectType = Image\nNDims = 3\nDimSize = 4 3 2\n") +
                                 "ElementSpacing = 0.5 1 2\nOffset = 1 2 3\n" +
                                 "TransformMatrix = 0 1 0 -1 0 0 0 0 1\n" +
                                 "BinaryDataByteOrderMSB = False\n" +
                                 (compressed ? "CompressedData = True\n" : "") +
                                 "ElementType = MET_UCHAR\nElementDataFile = LOCAL\n" + samples;
        Bytes mha{4};
        mha.insert(mha.end(), text.begin(), text.end());
        put(out / "fuzz_volume", compressed ? "small-z.mha" : "small.mha", mha);
    }
    fs::remove_all(tmp);
    std::printf("seeds written to %s\n", out.c_str());
    return 0;
}
