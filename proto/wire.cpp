#include "proto/wire.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string_view>
#include <type_traits>

#include "common/util/errors.hpp"
#include "common/wavelet/wavelet_layout.hpp"
#include "proto/byte_io.hpp"
#include "proto/map_codec.hpp"
#include "proto/node_codec.hpp"
#include "proto/payload_reader.hpp"

namespace fovea::proto {

namespace {

/// A message's reader: the shared field reader plus the protocol's own field kinds (finite
/// numbers, UTF-8 strings, dims, foveas, display ranges) and the session's version, which
/// picks the layout of Opened and DatasetList.
class MessageReader : public FieldReader {
  public:
    MessageReader(std::span<const std::uint8_t> bytes, const char* message, std::string* why,
                  std::uint16_t version)
        : FieldReader(bytes, message, why, Naming::member_path), m_version(version) {}

    std::uint16_t version() const { return m_version; }

    /// A finite f64.
    bool finite(std::string_view field, double& v) {
        if (!read(field, v)) return false;
        if (!std::isfinite(v)) return fail(field, number_text(v) + " is not finite");
        return true;
    }
    /// A finite f64 >= 0.
    bool non_negative(std::string_view field, double& v) {
        if (!finite(field, v)) return false;
        if (v < 0) return fail(field, number_text(v) + " is negative");
        return true;
    }
    /// A finite f64 > 0.
    bool positive(std::string_view field, double& v) {
        if (!finite(field, v)) return false;
        if (!(v > 0)) return fail(field, number_text(v) + " is not positive");
        return true;
    }

    /// u16 length, then that many bytes of UTF-8, length <= max_string_bytes.
    bool str(std::string_view field, std::string& s) {
        std::uint16_t length = 0;
        if (!read(field, length)) return false;
        if (length > max_string_bytes) {
            return fail(field, std::to_string(length) + " bytes is over the " +
                                   std::to_string(max_string_bytes) + "-byte limit");
        }
        std::span<const std::uint8_t> bytes;
        if (!take(field, length, bytes)) return false;
        s.assign(reinterpret_cast<const char*>(bytes.data()), bytes.size());
        const std::size_t good = valid_utf8_prefix(s);
        if (good != s.size()) {
            return fail(field, "not valid UTF-8 (byte " + std::to_string(good) + ")");
        }
        return true;
    }

    /// u32 length that must equal the bytes left less `after` (the fixed fields that follow
    /// them), then those bytes.
    bool tail_bytes(std::string_view field, std::vector<std::uint8_t>& out, std::size_t after = 0) {
        std::uint32_t length = 0;
        if (!read(field, length)) return false;
        const std::size_t left = remaining();
        if (left < after) {
            return fail(field, std::to_string(left) + " bytes follow, too few for the " +
                                   std::to_string(after) + " bytes of the fields after it");
        }
        if (length != left - after) {
            return fail(field, "length " + std::to_string(length) + " but " +
                                   std::to_string(left - after) + " bytes follow" +
                                   (after ? " before the " + std::to_string(after) +
                                                " bytes of the fields after it"
                                          : std::string()));
        }
        std::span<const std::uint8_t> bytes;
        take(field, length, bytes);
        out.assign(bytes.begin(), bytes.end());
        return true;
    }

    /// Three u32 sides, each in [1, max_side], whose product is <= max_voxels.
    bool dims(std::string_view field, common::Dims3& d) {
        for (int i = 0; i < 3; ++i) {
            std::uint32_t side = 0;
            if (!read(field, side)) return false;
            if (side < 1 || side > common::volume_limits::max_side) {
                return fail(field, std::to_string(side) + " is outside [1, " +
                                       std::to_string(common::volume_limits::max_side) + "]");
            }
            d[i] = side;
        }
        if (common::voxel_count(d) > common::volume_limits::max_voxels) {
            return fail(field, std::to_string(common::voxel_count(d)) + " voxels is over the " +
                                   std::to_string(common::volume_limits::max_voxels) + " limit");
        }
        return true;
    }

    bool scalar_type(std::string_view field, common::ScalarType& t) {
        std::uint8_t v = 0;
        if (!read(field, v)) return false;
        if (v > static_cast<std::uint8_t>(common::ScalarType::f32)) {
            return fail(field, std::to_string(v) + " is not a known scalar type");
        }
        t = static_cast<common::ScalarType>(v);
        return true;
    }

    bool levels(std::string_view field, std::uint8_t& v) {
        if (!read(field, v)) return false;
        if (v > common::max_levels) {
            return fail(field, std::to_string(v) + " is above the " +
                                   std::to_string(common::max_levels) + "-level limit");
        }
        return true;
    }

    bool fovea(FoveaSpec& f) {
        std::uint8_t kind = 0;
        if (!read("fovea.kind", kind)) return false;
        if (kind > static_cast<std::uint8_t>(FoveaKind::world_mm)) {
            return fail("fovea.kind", std::to_string(kind) + " is not a known fovea kind");
        }
        f.kind = static_cast<FoveaKind>(kind);
        for (double& v : f.value) {
            if (!finite("fovea.value", v)) return false;
        }
        return true;
    }

    /// display_lo, display_hi (version 3): finite, lo <= hi, inside [value_min, value_max].
    bool display_range(std::optional<DisplayRange>& d, double value_min, double value_max) {
        DisplayRange r;
        if (!finite("display_lo", r.lo) || !finite("display_hi", r.hi)) return false;
        if (r.lo < value_min) {
            return fail("display_lo",
                        number_text(r.lo) + " is below value_min " + number_text(value_min));
        }
        if (r.hi > value_max) {
            return fail("display_hi",
                        number_text(r.hi) + " is above value_max " + number_text(value_max));
        }
        if (r.lo > r.hi) {
            return fail("display_lo",
                        number_text(r.lo) + " is above display_hi " + number_text(r.hi));
        }
        d = r;
        return true;
    }

    /// Succeeds for an empty payload (ListDatasets, Pause, Resume, Close).
    bool empty() {
        if (remaining() == 0) return true;
        return fail("", "payload must be empty, got " + bytes_text(remaining()));
    }

  private:
    std::uint16_t m_version;
};

// ---------------------------------------------------------------------------------------------
// Payload encoders

void put_string(ByteWriter& w, const std::string& s) {
    FOVEA_CHECK(s.size() <= max_string_bytes);
    w.str(s);
}

void put_dims(ByteWriter& w, const common::Dims3& d) {
    for (std::int64_t side : d) {
        FOVEA_CHECK(side >= 0 && side <= 0xffffffffLL);
        w.u32(static_cast<std::uint32_t>(side));
    }
}

void put_fovea(ByteWriter& w, const FoveaSpec& f) {
    w.u8(static_cast<std::uint8_t>(f.kind));
    for (double v : f.value) w.f64(v);
}

/// An Error sentence cut to the string limit on a character boundary, bad UTF-8 bytes as '?':
/// a refusal must always be sendable, whatever text (a path, an exception) went into it.
std::string sendable_sentence(std::string s) {
    std::size_t i = 0;
    while (i < s.size()) {
        const std::size_t good = valid_utf8_prefix(std::string_view(s).substr(i));
        i += good;
        if (i < s.size()) s[i++] = '?';
    }
    if (s.size() > max_string_bytes) {
        std::size_t cut = max_string_bytes;
        while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xc0) == 0x80) --cut;
        s.resize(cut);
    }
    return s;
}

void encode_payload(ByteWriter& w, const Hello& m) {
    w.u16(m.min_version);
    w.u16(m.max_version);
    put_string(w, m.client_name);
    put_string(w, m.token);
}
void encode_payload(ByteWriter& w, const Welcome& m) {
    w.u16(m.version);
    put_string(w, m.server_name);
    w.u32(m.max_payload_bytes);
    w.u32(m.max_batch_nodes);
}
void encode_payload(ByteWriter&, const ListDatasets&) {}
// Version 3's display range; a message built without one says "the whole value range".
void put_display_range(ByteWriter& w, const std::optional<DisplayRange>& d, double value_min,
                       double value_max) {
    const DisplayRange r = d.value_or(DisplayRange{value_min, value_max});
    w.f64(r.lo);
    w.f64(r.hi);
}

DatasetInfo map_in_volume_slots(const DatasetInfo& map) {
    const MapFacts& f = map.map;
    DatasetInfo d;
    d.name = map.name;
    d.kind = DatasetKind::map;
    d.dims = {f.finest_tiles_per_side, f.finest_tiles_per_side, 1};
    d.type = common::ScalarType::u8;
    d.spacing = {f.finest_tile_deg, f.finest_tile_deg, 1};
    d.levels = f.zooms;
    d.value_min = 0;
    d.value_max = double(f.features);
    return d;
}

void encode_payload(ByteWriter& w, const DatasetList& m, std::uint16_t version) {
    FOVEA_CHECK(m.datasets.size() <= max_datasets);
    w.u32(static_cast<std::uint32_t>(m.datasets.size()));
    for (const DatasetInfo& entry : m.datasets) {
        // A map rides in the volume slots (PROTOCOL.md §3.4): its finest tiles as dims, its
        // zooms as levels, its feature count as value_max.
        const DatasetInfo d = entry.kind == DatasetKind::map ? map_in_volume_slots(entry) : entry;
        put_string(w, d.name);
        w.u8(static_cast<std::uint8_t>(d.kind));
        put_dims(w, d.dims);
        w.u8(static_cast<std::uint8_t>(d.type));
        for (double s : d.spacing) w.f64(s);
        w.u8(d.levels);
        w.f64(d.value_min);
        w.f64(d.value_max);
        if (version >= display_range_version) {
            put_display_range(w, d.display, d.value_min, d.value_max);
        }
    }
}
void encode_payload(ByteWriter& w, const Open& m) {
    put_string(w, m.dataset);
    put_fovea(w, m.fovea);
    w.u64(m.bandwidth_bps);
    w.f64(m.stop_rate);
    w.f64(m.quantization_step);
}
void encode_payload(ByteWriter& w, const Opened& m, std::uint16_t version) {
    put_dims(w, m.dims);
    put_dims(w, m.padded);
    w.u8(m.levels);
    for (double s : m.spacing) w.f64(s);
    for (double a : m.affine) w.f64(a);
    w.u8(static_cast<std::uint8_t>(m.type));
    w.u8(static_cast<std::uint8_t>(m.coefficients));
    w.f64(m.value_min);
    w.f64(m.value_max);
    w.u64(m.total_nodes);
    FOVEA_CHECK(m.approximation.size() <= max_payload_bytes);
    w.u32(static_cast<std::uint32_t>(m.approximation.size()));
    w.bytes(m.approximation);
    if (version >= display_range_version) {
        put_display_range(w, m.display, m.value_min, m.value_max);
    }
}

void encode_payload(ByteWriter& w, const NodeBatch& m) {
    w.u32(m.shell);
    w.u32(m.complete_rate);
    w.u32(m.node_count);
    w.u8(static_cast<std::uint8_t>(m.encoding));
    w.f64(m.quantization_step);
    FOVEA_CHECK(m.payload.size() <= max_payload_bytes);
    w.u32(static_cast<std::uint32_t>(m.payload.size()));
    w.bytes(m.payload);
}
void encode_payload(ByteWriter& w, const SetFovea& m) { put_fovea(w, m.fovea); }
void encode_payload(ByteWriter&, const Pause&) {}
void encode_payload(ByteWriter&, const Resume&) {}
void encode_payload(ByteWriter&, const Close&) {}
void encode_payload(ByteWriter& w, const Done& m) {
    w.u64(m.nodes_sent);
    w.u32(m.complete_rate);
}
void encode_payload(ByteWriter& w, const MapOpened& m) {
    w.f64(m.west);
    w.f64(m.south);
    w.f64(m.side_deg);
    w.u8(m.zooms);
    w.u32(m.units_per_tile);
    w.u32(m.total_tiles);
    w.u32(static_cast<std::uint32_t>(m.topology.size()));
    w.bytes(m.topology);
}

void encode_payload(ByteWriter& w, const TileBatch& m) {
    w.u32(m.shell);
    w.u32(m.complete_rate);
    w.u32(m.tile_count);
    w.u32(static_cast<std::uint32_t>(m.payload.size()));
    w.bytes(m.payload);
}

void encode_payload(ByteWriter& w, const SetLimits& m) {
    w.u64(m.bandwidth_bps);
    w.f64(m.stop_rate);
}

void encode_payload(ByteWriter& w, const Error& m) {
    w.u16(static_cast<std::uint16_t>(m.code));
    w.str(sendable_sentence(m.sentence));
}

// The messages whose layout does not depend on the version.
template <class M>
void encode_payload(ByteWriter& w, const M& m, std::uint16_t) {
    encode_payload(w, m);
}

// ---------------------------------------------------------------------------------------------
// Payload decoders

bool decode_payload(MessageReader& r, Hello& m) {
    r.read("min_version", m.min_version) && r.read("max_version", m.max_version);
    if (r.failed()) return false;
    if (m.min_version < 1) return r.fail("min_version", "0 is not a protocol version");
    if (m.min_version > m.max_version) {
        return r.fail("min_version", std::to_string(m.min_version) + " is above max_version " +
                                         std::to_string(m.max_version));
    }
    r.str("client_name", m.client_name) && r.str("token", m.token);
    return r.finish();
}

bool decode_payload(MessageReader& r, Welcome& m) {
    if (!r.read("version", m.version)) return false;
    if (m.version < 1) return r.fail("version", "0 is not a protocol version");
    if (!r.str("server_name", m.server_name)) return false;
    if (!r.read("max_payload_bytes", m.max_payload_bytes)) return false;
    if (m.max_payload_bytes < min_payload_limit || m.max_payload_bytes > max_payload_bytes) {
        return r.fail("max_payload_bytes", std::to_string(m.max_payload_bytes) + " is outside [" +
                                               std::to_string(min_payload_limit) + ", " +
                                               std::to_string(max_payload_bytes) + "]");
    }
    if (!r.read("max_batch_nodes", m.max_batch_nodes)) return false;
    if (m.max_batch_nodes > max_batch_nodes) {
        return r.fail("max_batch_nodes", std::to_string(m.max_batch_nodes) + " is over the " +
                                             std::to_string(max_batch_nodes) + " limit");
    }
    return r.finish();
}

/// Fewest bytes one DatasetList entry takes (an empty name): lets a count be refused when the
/// payload could not hold that many entries, before anything is reserved.
constexpr std::size_t min_dataset_entry_bytes = 2 + 1 + 12 + 1 + 24 + 1 + 16;
/// The same from version 3, with the display range.
constexpr std::size_t min_dataset_entry_bytes_v3 = min_dataset_entry_bytes + 16;

// Moves a map entry's facts out of the volume slots they ride in (PROTOCOL.md §3.4) into
// DatasetInfo::map, leaving the volume fields at their defaults.
bool take_map_facts(MessageReader& r, DatasetInfo& d) {
    if (d.value_min != 0 || !(d.value_max <= double(max_map_features)) ||
        d.value_max != std::floor(d.value_max)) {
        return r.fail("value_max", "a map's feature count " + number_text(d.value_max) +
                                       " is not an integer in [0, " +
                                       std::to_string(max_map_features) + "] (value_min " +
                                       number_text(d.value_min) + ")");
    }
    DatasetInfo facts;
    facts.name = std::move(d.name);
    facts.kind = DatasetKind::map;
    facts.map = {d.levels, static_cast<std::uint32_t>(d.dims[0]), d.spacing[0],
                 static_cast<std::uint64_t>(d.value_max)};
    d = std::move(facts);
    return true;
}

bool decode_payload(MessageReader& r, DatasetList& m) {
    std::uint32_t count = 0;
    if (!r.read("count", count)) return false;
    if (count > max_datasets) {
        return r.fail("count", std::to_string(count) + " is over the " +
                                   std::to_string(max_datasets) + " limit");
    }
    const std::size_t entry_bytes =
        r.version() >= display_range_version ? min_dataset_entry_bytes_v3 : min_dataset_entry_bytes;
    if (std::uint64_t(count) * entry_bytes > r.remaining()) {
        return r.fail("count", std::to_string(count) + " entries cannot fit in the " +
                                   std::to_string(r.remaining()) + " bytes that follow");
    }
    m.datasets.clear();
    m.datasets.resize(count);
    for (std::uint32_t i = 0; i < count; ++i) {
        DatasetInfo& d = m.datasets[i];
        r.set_prefix("datasets[" + std::to_string(i) + "].");
        if (!r.str("name", d.name)) return false;
        std::uint8_t kind = 0;
        if (!r.read("kind", kind)) return false;
        if (kind > static_cast<std::uint8_t>(DatasetKind::map)) {
            return r.fail("kind", std::to_string(kind) + " is not a known data set kind");
        }
        d.kind = static_cast<DatasetKind>(kind);
        if (!r.dims("dims", d.dims) || !r.scalar_type("type", d.type)) return false;
        for (double& s : d.spacing) {
            if (!r.positive("spacing", s)) return false;
        }
        if (!r.levels("levels", d.levels) || !r.finite("value_min", d.value_min) ||
            !r.finite("value_max", d.value_max)) {
            return false;
        }
        if (d.value_min > d.value_max) {
            return r.fail("value_min", number_text(d.value_min) + " is above value_max " +
                                           number_text(d.value_max));
        }
        if (r.version() >= display_range_version &&
            !r.display_range(d.display, d.value_min, d.value_max)) {
            return false;
        }
        if (d.kind == DatasetKind::map && !take_map_facts(r, d)) return false;
    }
    r.set_prefix("");
    return r.finish();
}

bool decode_payload(MessageReader& r, Open& m) {
    r.str("dataset", m.dataset) && r.fovea(m.fovea) && r.read("bandwidth_bps", m.bandwidth_bps) &&
        r.non_negative("stop_rate", m.stop_rate) &&
        r.non_negative("quantization_step", m.quantization_step);
    return r.finish();
}

bool decode_payload(MessageReader& r, Opened& m) {
    if (!r.dims("dims", m.dims)) return false;
    common::Dims3 padded{};
    for (int i = 0; i < 3; ++i) {
        std::uint32_t side = 0;
        if (!r.read("padded", side)) return false;
        padded[i] = side;
    }
    if (!r.levels("levels", m.levels)) return false;
    // The padding is implied by dims and L (wavelet_layout.hpp); a peer must agree with it.
    const std::int64_t unit = std::int64_t{1} << m.levels;
    for (int i = 0; i < 3; ++i) {
        const std::int64_t expected = (m.dims[i] + unit - 1) / unit * unit;
        if (padded[i] != expected) {
            return r.fail("padded",
                          std::to_string(padded[i]) + " is not dims " + std::to_string(m.dims[i]) +
                              " rounded up to a multiple of 2^" + std::to_string(m.levels) + " (" +
                              std::to_string(expected) + ")");
        }
    }
    m.padded = padded;
    const std::uint64_t cells = std::uint64_t(common::voxel_count(padded)) >> (3 * m.levels);
    if (cells > max_approximation_cells) {
        return r.fail("levels", std::to_string(m.levels) + " leaves an approximation of " +
                                    std::to_string(cells) + " cells, over the " +
                                    std::to_string(max_approximation_cells) + " limit");
    }
    for (double& s : m.spacing) {
        if (!r.positive("spacing", s)) return false;
    }
    for (double& a : m.affine) {
        if (!r.finite("affine", a)) return false;
    }
    if (!r.scalar_type("type", m.type)) return false;
    std::uint8_t coefficients = 0;
    if (!r.read("coefficients", coefficients)) return false;
    if (coefficients > static_cast<std::uint8_t>(CoefficientType::f32)) {
        return r.fail("coefficients",
                      std::to_string(coefficients) + " is not a known coefficient type");
    }
    m.coefficients = static_cast<CoefficientType>(coefficients);
    const CoefficientType implied =
        common::is_integer(m.type) ? CoefficientType::i32 : CoefficientType::f32;
    if (m.coefficients != implied) {
        return r.fail("coefficients",
                      std::string(m.coefficients == CoefficientType::i32 ? "i32" : "f32") +
                          " does not match scalar type " + std::string(common::to_string(m.type)));
    }
    if (!r.finite("value_min", m.value_min) || !r.finite("value_max", m.value_max)) return false;
    if (m.value_min > m.value_max) {
        return r.fail("value_min",
                      number_text(m.value_min) + " is above value_max " + number_text(m.value_max));
    }
    if (!r.read("total_nodes", m.total_nodes)) return false;
    std::uint64_t all_nodes = 0;
    for (int level = 0; level < m.levels; ++level) {
        all_nodes += std::uint64_t(common::voxel_count(padded)) >> (3 * (m.levels - level));
    }
    if (m.total_nodes > all_nodes) {
        return r.fail("total_nodes", std::to_string(m.total_nodes) + " is more than the " +
                                         std::to_string(all_nodes) + " nodes of the grid");
    }
    if (r.version() < display_range_version) {
        r.tail_bytes("approximation", m.approximation);
        return r.finish();
    }
    if (!r.tail_bytes("approximation", m.approximation, 16)) return false;
    r.display_range(m.display, m.value_min, m.value_max);
    return r.finish();
}

bool decode_payload(MessageReader& r, NodeBatch& m) {
    if (!r.read("shell", m.shell) || !r.read("complete_rate", m.complete_rate) ||
        !r.read("node_count", m.node_count)) {
        return false;
    }
    if (m.node_count > max_batch_nodes) {
        return r.fail("node_count", std::to_string(m.node_count) + " is over the " +
                                        std::to_string(max_batch_nodes) + " limit");
    }
    std::uint8_t encoding = 0;
    if (!r.read("encoding", encoding)) return false;
    if (encoding > static_cast<std::uint8_t>(BatchEncoding::modelled_quantized)) {
        return r.fail("encoding", std::to_string(encoding) + " is not a known batch encoding");
    }
    m.encoding = static_cast<BatchEncoding>(encoding);
    if (!r.finite("quantization_step", m.quantization_step)) return false;
    if (!is_quantized(m.encoding) && m.quantization_step != 0) {
        return r.fail("quantization_step",
                      number_text(m.quantization_step) + " is not 0 in a lossless batch");
    }
    if (is_quantized(m.encoding) && !(m.quantization_step > 0)) {
        return r.fail("quantization_step",
                      number_text(m.quantization_step) + " is not positive in a quantized batch");
    }
    r.tail_bytes("payload", m.payload);
    return r.finish();
}

bool decode_payload(MessageReader& r, SetFovea& m) {
    r.fovea(m.fovea);
    return r.finish();
}

bool decode_payload(MessageReader& r, ListDatasets&) { return r.empty(); }
bool decode_payload(MessageReader& r, Pause&) { return r.empty(); }
bool decode_payload(MessageReader& r, Resume&) { return r.empty(); }
bool decode_payload(MessageReader& r, Close&) { return r.empty(); }

bool decode_payload(MessageReader& r, Done& m) {
    r.read("nodes_sent", m.nodes_sent) && r.read("complete_rate", m.complete_rate);
    return r.finish();
}

bool decode_payload(MessageReader& r, Error& m) {
    // Any code is accepted: a newer peer may know codes this one does not.
    std::uint16_t code = 0;
    r.read("code", code) && r.str("sentence", m.sentence);
    m.code = static_cast<ErrorCode>(code);
    return r.finish();
}

bool decode_payload(MessageReader& r, MapOpened& m) {
    if (!r.finite("west", m.west) || !r.finite("south", m.south) ||
        !r.finite("side_deg", m.side_deg)) {
        return false;
    }
    if (m.west < -180 || m.west > 180 || m.south < -90 || m.south > 90) {
        return r.fail("west", "the extent's corner is not a lon/lat position");
    }
    if (!(m.side_deg > 0) || m.side_deg > 360) {
        return r.fail("side_deg", number_text(m.side_deg) + " is not in (0, 360]");
    }
    if (!r.read("zooms", m.zooms)) return false;
    if (m.zooms < 1 || m.zooms > 16) {
        return r.fail("zooms", std::to_string(m.zooms) + " is not in 1..16");
    }
    if (!r.read("units_per_tile", m.units_per_tile)) return false;
    if (m.units_per_tile < 16 || m.units_per_tile > (1u << 20)) {
        return r.fail("units_per_tile", std::to_string(m.units_per_tile) + " is not in 16..2^20");
    }
    if (!r.read("total_tiles", m.total_tiles)) return false;
    r.tail_bytes("topology", m.topology);
    return r.finish();
}

bool decode_payload(MessageReader& r, TileBatch& m) {
    if (!r.read("shell", m.shell) || !r.read("complete_rate", m.complete_rate) ||
        !r.read("tile_count", m.tile_count)) {
        return false;
    }
    if (m.tile_count > max_batch_tiles) {
        return r.fail("tile_count", std::to_string(m.tile_count) + " is over the " +
                                        std::to_string(max_batch_tiles) + " limit");
    }
    r.tail_bytes("payload", m.payload);
    return r.finish();
}

bool decode_payload(MessageReader& r, SetLimits& m) {
    if (!r.read("bandwidth_bps", m.bandwidth_bps) || !r.finite("stop_rate", m.stop_rate)) {
        return false;
    }
    if (m.stop_rate < 0) return r.fail("stop_rate", number_text(m.stop_rate) + " is negative");
    return r.finish();
}

template <class M>
DecodeStatus decode_as(const Frame& frame, Message& message, std::string* why,
                       std::uint16_t version) {
    M m;
    MessageReader reader(frame.payload, message_type_name(frame.type), why, version);
    if (!decode_payload(reader, m)) return DecodeStatus::malformed;
    message = std::move(m);
    return DecodeStatus::ok;
}

}  // namespace

bool is_known_message_type(std::uint16_t type) {
    return type >= static_cast<std::uint16_t>(MessageType::hello) &&
           type <= static_cast<std::uint16_t>(MessageType::set_limits);
}

const char* message_type_name(MessageType type) {
    switch (type) {
        case MessageType::hello:
            return "Hello";
        case MessageType::welcome:
            return "Welcome";
        case MessageType::list_datasets:
            return "ListDatasets";
        case MessageType::dataset_list:
            return "DatasetList";
        case MessageType::open:
            return "Open";
        case MessageType::opened:
            return "Opened";
        case MessageType::node_batch:
            return "NodeBatch";
        case MessageType::set_fovea:
            return "SetFovea";
        case MessageType::pause:
            return "Pause";
        case MessageType::resume:
            return "Resume";
        case MessageType::close:
            return "Close";
        case MessageType::done:
            return "Done";
        case MessageType::error:
            return "Error";
        case MessageType::map_opened:
            return "MapOpened";
        case MessageType::tile_batch:
            return "TileBatch";
        case MessageType::set_limits:
            return "SetLimits";
    }
    return "unknown";
}

std::optional<std::uint16_t> negotiate_version(const Hello& hello) {
    const std::uint16_t highest = std::min(hello.max_version, protocol_version);
    if (highest < std::max(hello.min_version, min_protocol_version)) return std::nullopt;
    return highest;
}

Hello make_hello(std::string client_name, std::string token) {
    return {min_protocol_version, protocol_version, std::move(client_name), std::move(token)};
}

namespace {
std::string spoken_versions() {
    return std::to_string(min_protocol_version) + "–" + std::to_string(protocol_version);
}
}  // namespace

std::string version_refusal(const Hello& hello) {
    return "the client speaks versions " + std::to_string(hello.min_version) + "–" +
           std::to_string(hello.max_version) + ", this server speaks " + spoken_versions();
}

bool speaks_version(std::uint16_t version) {
    return version >= min_protocol_version && version <= protocol_version;
}

std::string welcome_refusal(std::uint16_t version) {
    return "the server chose protocol version " + std::to_string(version) +
           ", which this client did not offer (it speaks " + spoken_versions() + ")";
}

MessageType message_type(const Message& message) {
    // The variant's alternatives are in MessageType order, from hello = 1.
    static_assert(std::variant_size_v<Message> ==
                  static_cast<std::size_t>(MessageType::set_limits));
    return static_cast<MessageType>(message.index() + 1);
}

void append_message(std::vector<std::uint8_t>& out, const Message& message, std::uint16_t version) {
    // Write the payload in place after a header placeholder, then seal it: no second copy
    // of a large NodeBatch.
    const std::size_t header_at = out.size();
    out.resize(header_at + frame_header_bytes);
    ByteWriter w(out);
    std::visit([&](const auto& m) { encode_payload(w, m, version); }, message);
    seal_frame(out, header_at, message_type(message));
}

DecodeStatus decode_message(const Frame& frame, Message& message, std::string* why,
                            std::uint16_t version) {
    switch (frame.type) {
        case MessageType::hello:
            return decode_as<Hello>(frame, message, why, version);
        case MessageType::welcome:
            return decode_as<Welcome>(frame, message, why, version);
        case MessageType::list_datasets:
            return decode_as<ListDatasets>(frame, message, why, version);
        case MessageType::dataset_list:
            return decode_as<DatasetList>(frame, message, why, version);
        case MessageType::open:
            return decode_as<Open>(frame, message, why, version);
        case MessageType::opened:
            return decode_as<Opened>(frame, message, why, version);
        case MessageType::node_batch:
            return decode_as<NodeBatch>(frame, message, why, version);
        case MessageType::set_fovea:
            return decode_as<SetFovea>(frame, message, why, version);
        case MessageType::pause:
            return decode_as<Pause>(frame, message, why, version);
        case MessageType::resume:
            return decode_as<Resume>(frame, message, why, version);
        case MessageType::close:
            return decode_as<Close>(frame, message, why, version);
        case MessageType::done:
            return decode_as<Done>(frame, message, why, version);
        case MessageType::error:
            return decode_as<Error>(frame, message, why, version);
        case MessageType::map_opened:
            return decode_as<MapOpened>(frame, message, why, version);
        case MessageType::tile_batch:
            return decode_as<TileBatch>(frame, message, why, version);
        case MessageType::set_limits:
            return decode_as<SetLimits>(frame, message, why, version);
    }
    if (why) *why = "frame: message type " + std::to_string(unsigned(frame.type)) + " is unknown";
    return DecodeStatus::unknown_type;
}

}  // namespace fovea::proto
