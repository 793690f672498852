#pragma once
// Frames and messages of the fovea wire protocol (PROTOCOL.md), as plain functions over bytes.
// No sockets, no files: the server's sessions and the client's connection feed bytes in and
// take bytes out. Every decoder checks every length against a limit before it allocates and
// answers with a status, never an exception.
//
// Frame layout (all integers little-endian):
//
//   offset  size  field
//   0       4     magic "FVEA"
//   4       2     protocol version (1)
//   6       2     message type (MessageType)
//   8       4     payload length in bytes (<= the receiver's max_payload_bytes)
//   12      4     CRC-32 (zlib's) of the payload
//   16      n     payload

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "common/volume/volume.hpp"

namespace fovea::proto {

/// The first four bytes of every frame, "FVEA".
constexpr std::array<std::uint8_t, 4> frame_magic{'F', 'V', 'E', 'A'};
/// The highest protocol version this build speaks (PROTOCOL.md §7.2): 2 adds the modelled
/// NodeBatch encodings, 3 the display range of Opened and DatasetList. The frame format's
/// version stays 1 (frame_version).
constexpr std::uint16_t protocol_version = 3;
/// The first protocol version whose Opened and DatasetList carry display_lo, display_hi.
constexpr std::uint16_t display_range_version = 3;
/// The lowest protocol version this build speaks.
constexpr std::uint16_t min_protocol_version = 1;
/// The version of the frame header's layout (PROTOCOL.md §2).
constexpr std::uint16_t frame_version = 1;
/// Bytes of a frame header (PROTOCOL.md §2).
constexpr std::size_t frame_header_bytes = 16;
/// Default and hard upper bound of a frame's payload: 16 MiB.
constexpr std::uint32_t max_payload_bytes = 16u << 20;
/// Longest string field (names, tokens, sentences), bytes of UTF-8.
constexpr std::size_t max_string_bytes = 4096;
/// Most tiles one TileBatch may carry.
constexpr std::uint32_t max_batch_tiles = 4096;
/// Most entries in a DatasetList.
constexpr std::size_t max_datasets = 4096;
/// The smallest max_payload_bytes a Welcome may announce: every client message fits in it.
constexpr std::uint32_t min_payload_limit = 1u << 16;
/// Most cells of Opened's level-0 approximation (16 MiB of coefficients before zstd).
constexpr std::uint64_t max_approximation_cells = std::uint64_t{1} << 22;

/// Message types: fixed numbers, never reused (PROTOCOL.md §3).
enum class MessageType : std::uint16_t {
    hello = 1,
    welcome = 2,
    list_datasets = 3,
    dataset_list = 4,
    open = 5,
    opened = 6,
    node_batch = 7,
    set_fovea = 8,
    pause = 9,
    resume = 10,
    close = 11,
    done = 12,
    error = 13,
    map_opened = 14,
    tile_batch = 15,
    set_limits = 16,
};

/// True for the numbers above.
bool is_known_message_type(std::uint16_t type);
/// "Hello", "Welcome", … ("unknown" for a number outside MessageType).
const char* message_type_name(MessageType type);

/// Wire error codes carried by Error: fixed numbers, documented in PROTOCOL.md §5.
enum class ErrorCode : std::uint16_t {
    malformed_frame = 1,      ///< bad magic, or a payload that does not parse
    unsupported_version = 2,  ///< frame or Hello version the peer does not speak
    frame_too_large = 3,      ///< payload length above the limit
    bad_checksum = 4,         ///< payload CRC mismatch
    unknown_message = 5,      ///< message type not in MessageType
    unexpected_message = 6,   ///< a known message at the wrong time (Open before Hello, …)
    unauthorized = 7,         ///< missing or wrong token
    unknown_dataset = 8,      ///< no data set of that name
    invalid_name = 9,         ///< a name with a path separator, "..", or bad characters
    bad_fovea = 10,           ///< fovea outside the data set
    bad_argument = 11,        ///< another field out of its domain
    server_busy = 12,         ///< --max-clients reached
    timeout = 13,             ///< idle or stalled peer
    internal = 14,            ///< the server's own failure; the session ends, the server stays
    shutting_down = 15,       ///< the server is stopping
};

// ---------------------------------------------------------------------------------------------
// Frames

/// What a decoder says about the bytes it was given.
enum class DecodeStatus {
    ok,
    need_more,  ///< a prefix of a valid frame: feed more bytes
    bad_magic,
    bad_version,
    too_large,  ///< payload length above the limit
    bad_checksum,
    unknown_type,
    malformed,  ///< a payload that does not parse as its message
};
/// "ok", "need_more", "bad_magic", …
const char* to_string(DecodeStatus status);
/// The wire error code that answers a decode failure.
ErrorCode error_code_for(DecodeStatus status);

/// One decoded frame: its type and its payload bytes (checksum already verified).
struct Frame {
    MessageType type{};
    std::vector<std::uint8_t> payload;
};

/// Appends one frame (header + payload) to `out`. The payload must be <= max_payload_bytes.
void append_frame(std::vector<std::uint8_t>& out, MessageType type,
                  std::span<const std::uint8_t> payload);

/// Writes the header of the frame whose payload is everything in `out` after the
/// frame_header_bytes reserved at `header_at`: how a message is written in place, with no
/// second copy of its payload.
void seal_frame(std::vector<std::uint8_t>& out, std::size_t header_at, MessageType type);

/// Decodes the one frame that starts at bytes[0]: ok (frame filled, `consumed` = header +
/// payload), need_more for a valid prefix, or the failure. Header fields are judged as soon as
/// their bytes are present (magic, version, length, type), before any payload arrives.
DecodeStatus decode_frame(std::span<const std::uint8_t> bytes, std::uint32_t max_payload,
                          Frame& frame, std::size_t& consumed);

/// Incremental frame decoder: the parser knows nothing of the socket. Feed it bytes as they
/// arrive; next() yields complete frames. After a failure status the decoder stays failed.
class FrameDecoder {
  public:
    /// `max_payload` is clamped to max_payload_bytes.
    explicit FrameDecoder(std::uint32_t max_payload = max_payload_bytes);
    /// Appends received bytes to the decoder's buffer (dropping what next() has consumed);
    /// ignored once the decoder has failed.
    void feed(std::span<const std::uint8_t> bytes);
    /// Takes the next frame: ok (frame filled), need_more, or a failure.
    DecodeStatus next(Frame& frame);
    /// Bytes buffered but not yet returned as frames.
    std::size_t buffered() const { return m_buffer.size() - m_start; }

  private:
    std::uint32_t m_max_payload;
    std::vector<std::uint8_t> m_buffer;
    std::size_t m_start = 0;
    std::optional<DecodeStatus> m_failure;
};

// ---------------------------------------------------------------------------------------------
// Messages (payload layouts in PROTOCOL.md §3)

/// Hello: the client's first message (PROTOCOL.md §3.1).
struct Hello {
    std::uint16_t min_version = min_protocol_version;
    std::uint16_t max_version = protocol_version;
    std::string client_name;
    std::string token;  ///< empty when the server needs none
    bool operator==(const Hello&) const = default;
};

/// Welcome: the server's answer to Hello (PROTOCOL.md §3.2).
struct Welcome {
    std::uint16_t version = protocol_version;
    std::string server_name;
    std::uint32_t max_payload_bytes = proto::max_payload_bytes;  ///< what the server accepts
    std::uint32_t max_batch_nodes = 0;                           ///< largest NodeBatch it sends
    bool operator==(const Welcome&) const = default;
};

/// ListDatasets: asks for the catalog; empty payload (PROTOCOL.md §3.3).
struct ListDatasets {
    bool operator==(const ListDatasets&) const = default;
};

/// What a data set holds: a volume, or a map (tiles; the map issue defines their payload).
enum class DatasetKind : std::uint8_t { volume = 0, map = 1 };

/// The values a transfer function spans by default (PROTOCOL.md §3.4, §3.6, version 3): the
/// data's 1st and 99th percentiles; finite, lo <= hi, inside [value_min, value_max].
struct DisplayRange {
    double lo = 0;
    double hi = 0;
    bool operator==(const DisplayRange&) const = default;
};

/// One catalog entry of a DatasetList.
/// A map's catalog facts. On the wire they ride in a volume entry's slots (PROTOCOL.md §3.4);
/// here they have names of their own.
struct MapFacts {
    std::uint8_t zooms = 0;                  ///< zoom levels of its tile pyramid, 1 .. 16
    std::uint32_t finest_tiles_per_side = 0;  ///< 2^(zooms − 1)
    double finest_tile_deg = 0;              ///< side of a finest tile, degrees
    std::uint64_t features = 0;              ///< features (regions and lines), ≤ 2^18
    bool operator==(const MapFacts&) const = default;
};

/// One catalog entry. A volume's facts are the fields from `dims` to `display`; a map's are
/// `map` (and those volume fields stay at their defaults).
struct DatasetInfo {
    std::string name;
    DatasetKind kind = DatasetKind::volume;
    common::Dims3 dims{0, 0, 0};
    common::ScalarType type = common::ScalarType::u8;
    common::Vec3 spacing{1, 1, 1};
    std::uint8_t levels = 0;
    double value_min = 0;
    double value_max = 0;
    /// Sent from version 3 (encoded as [value_min, value_max] when unset); nullopt from a
    /// version-1/2 peer.
    std::optional<DisplayRange> display;
    MapFacts map;  ///< kind == map only
    bool operator==(const DatasetInfo&) const = default;
};

/// DatasetList: the catalog, at most max_datasets entries (PROTOCOL.md §3.4).
struct DatasetList {
    std::vector<DatasetInfo> datasets;
    bool operator==(const DatasetList&) const = default;
};

/// How a fovea is named: a voxel index (volumes) or longitude/latitude in degrees (maps).
/// What a fovea's three numbers are (PROTOCOL.md §3.5); world_mm is for volumes, resolved
/// through the data set's affine.
enum class FoveaKind : std::uint8_t { voxel = 0, lon_lat = 1, world_mm = 2 };

/// A fovea as sent on the wire: its kind and three finite numbers.
struct FoveaSpec {
    FoveaKind kind = FoveaKind::voxel;
    std::array<double, 3> value{0, 0, 0};  ///< voxel i, j, k (integers), lon, lat, 0, or mm
    bool operator==(const FoveaSpec&) const = default;
};

/// Open: starts streaming one data set (PROTOCOL.md §3.5).
struct Open {
    std::string dataset;
    FoveaSpec fovea;
    std::uint64_t bandwidth_bps = 0;  ///< bits per second; 0 = no cap asked
    double stop_rate = 0;             ///< 0 = stream everything; else stop after ρ_eff < R
    double quantization_step = 0;     ///< 0 = lossless; > 0 = lossy mode (PROTOCOL.md §4.3)
    bool operator==(const Open&) const = default;
};

/// The coefficient type of a stream: int32 for integer sources, float32 for f32 sources.
enum class CoefficientType : std::uint8_t { i32 = 0, f32 = 1 };

/// Opened: the grid of the opened data set and its level-0 approximation (PROTOCOL.md §3.6).
struct Opened {
    common::Dims3 dims{0, 0, 0};
    common::Dims3 padded{0, 0, 0};
    std::uint8_t levels = 0;
    common::Vec3 spacing{1, 1, 1};
    std::array<double, 12> affine{};
    common::ScalarType type = common::ScalarType::u8;
    CoefficientType coefficients = CoefficientType::i32;
    double value_min = 0;
    double value_max = 0;
    std::uint64_t total_nodes = 0;  ///< nodes the full stream holds
    /// The level-0 approximation (padded / 2^L cells, x fastest), encoded as a node-less
    /// coefficient block (PROTOCOL.md §4.2).
    std::vector<std::uint8_t> approximation;
    /// Sent from version 3 (encoded as [value_min, value_max] when unset); nullopt from a
    /// version-1/2 peer.
    std::optional<DisplayRange> display;
    bool operator==(const Opened&) const = default;
};

/// How a NodeBatch's coefficients travel: exactly or quantized with a step (PROTOCOL.md §4.3),
/// in a zstd block of their own (§4.1) or through the stream's models (§4.6, version 2).
enum class BatchEncoding : std::uint8_t {
    lossless = 0,
    quantized = 1,
    modelled = 2,
    modelled_quantized = 3,
};
/// True for the encodings whose words are quantized (a step > 0 comes with them).
constexpr bool is_quantized(BatchEncoding e) {
    return e == BatchEncoding::quantized || e == BatchEncoding::modelled_quantized;
}
/// True for the encodings that need the stream's earlier batches (PROTOCOL.md §4.6).
constexpr bool is_modelled(BatchEncoding e) {
    return e == BatchEncoding::modelled || e == BatchEncoding::modelled_quantized;
}

/// NodeBatch: a block of nodes of one shell (PROTOCOL.md §3.7).
struct NodeBatch {
    std::uint32_t shell = 0;          ///< the shell these nodes belong to (1-based)
    std::uint32_t complete_rate = 0;  ///< shells complete after this batch
    std::uint32_t node_count = 0;
    BatchEncoding encoding = BatchEncoding::lossless;
    double quantization_step = 0;
    std::vector<std::uint8_t> payload;  ///< PROTOCOL.md §4.1 or §4.6
    bool operator==(const NodeBatch&) const = default;
};

/// SetFovea: moves the fovea of the open stream (PROTOCOL.md §3.8).
struct SetFovea {
    FoveaSpec fovea;
    bool operator==(const SetFovea&) const = default;
};
/// Pause: the server stops sending NodeBatch until Resume; empty payload.
struct Pause {
    bool operator==(const Pause&) const = default;
};
/// Resume: undoes Pause; empty payload.
struct Resume {
    bool operator==(const Resume&) const = default;
};
/// Close: the client ends the session; empty payload.
struct Close {
    bool operator==(const Close&) const = default;
};
/// Done: everything asked for has been sent (PROTOCOL.md §3.9).
struct Done {
    std::uint64_t nodes_sent = 0;
    std::uint32_t complete_rate = 0;
    bool operator==(const Done&) const = default;
};
/// Error: a refusal with its code and a sentence; the sender then closes (PROTOCOL.md §3.10).
struct Error {
    ErrorCode code = ErrorCode::internal;
    std::string sentence;
    bool operator==(const Error&) const = default;
};

/// Any message of the protocol.
/// The answer to Open for a map: the tile pyramid's frame and the map's topology (which arcs
/// make which features), PROTOCOL.md §3.14 and §4.4.
struct MapOpened {
    double west = 0;                     ///< the square extent's west edge, degrees of longitude
    double south = 0;                    ///< its south edge, degrees of latitude
    double side_deg = 1;                 ///< its side, degrees (> 0)
    std::uint8_t zooms = 1;              ///< zoom levels 0 … zooms−1 (1..16)
    std::uint32_t units_per_tile = 0;    ///< grid units across a finest-zoom tile (16..2^20)
    std::uint32_t total_tiles = 0;       ///< tiles the full stream holds
    std::vector<std::uint8_t> topology;  ///< zstd frame, PROTOCOL.md §4.4
    bool operator==(const MapOpened&) const = default;
};

/// Map tiles in foveal order, PROTOCOL.md §3.15 and §4.5.
struct TileBatch {
    std::uint32_t shell = 0;
    std::uint32_t complete_rate = 0;
    std::uint32_t tile_count = 0;
    std::vector<std::uint8_t> payload;  ///< zstd frame, PROTOCOL.md §4.5
    bool operator==(const TileBatch&) const = default;
};

/// Changes the running stream's limits (PROTOCOL.md §3.14): the bandwidth cap the client asks
/// for (still at most the server's) and the stop rate. Nothing already sent is sent again.
struct SetLimits {
    std::uint64_t bandwidth_bps = 0;  ///< 0 = no cap asked
    double stop_rate = 0;             ///< 0 = stream everything
    bool operator==(const SetLimits&) const = default;
};

using Message =
    std::variant<Hello, Welcome, ListDatasets, DatasetList, Open, Opened, NodeBatch, SetFovea,
                 Pause, Resume, Close, Done, Error, MapOpened, TileBatch, SetLimits>;

// Versions (PROTOCOL.md §7.2), decided here for both sides: the client offers every version
// this build speaks, the server picks the highest both speak, the client holds it to that.

/// The Hello this build sends: every version it speaks, min_protocol_version..protocol_version.
Hello make_hello(std::string client_name, std::string token);

/// The protocol version a server speaks with a client that sent `hello`: the highest version
/// both know, or nullopt (answer Error unsupported_version with version_refusal(hello)).
std::optional<std::uint16_t> negotiate_version(const Hello& hello);

/// Why no version suits `hello`: "the client speaks versions 4–5, this server speaks 1–3".
std::string version_refusal(const Hello& hello);

/// Whether a Welcome's version is one make_hello offered; a client refuses any other.
bool speaks_version(std::uint16_t version);

/// Why a Welcome's version is refused: "the server chose protocol version 9; this client
/// speaks 1–3".
std::string welcome_refusal(std::uint16_t version);

/// The MessageType of the alternative a Message holds.
MessageType message_type(const Message& message);

/// Encodes a message as one complete frame appended to `out`, in the layout of protocol
/// `version` (the session's, from Welcome; only Opened and DatasetList differ, §7.2).
void append_message(std::vector<std::uint8_t>& out, const Message& message,
                    std::uint16_t version = protocol_version);
/// Decodes a frame's payload as its message in the layout of protocol `version`. On
/// malformed, `why` says which field.
DecodeStatus decode_message(const Frame& frame, Message& message, std::string* why = nullptr,
                            std::uint16_t version = protocol_version);

}  // namespace fovea::proto
