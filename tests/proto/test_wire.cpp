// Frames and messages (proto/wire.hpp, PROTOCOL.md §2, §3): round trips, each corruption with
// its exact status, malformed payloads with the field named, and a fuzz-style loop.

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "proto/byte_io.hpp"
#include "proto/node_codec.hpp"
#include "proto/wire.hpp"
#include "tests/support/hand_bytes.hpp"

namespace fovea::proto {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes frame_of(const Message& m, std::uint16_t version = protocol_version) {
    Bytes out;
    append_message(out, m, version);
    return out;
}

Bytes payload_of(const Message& m, std::uint16_t version = protocol_version) {
    const Bytes f = frame_of(m, version);
    return Bytes(f.begin() + frame_header_bytes, f.end());
}

/// Decodes `payload` as a message of `type`; returns the status and fills `why`.
DecodeStatus decode_bytes(MessageType type, const Bytes& payload, std::string& why,
                          std::uint16_t version = protocol_version) {
    Frame frame{type, payload};
    Message m;
    return decode_message(frame, m, &why, version);
}

std::string why_of(MessageType type, const Bytes& payload,
                   std::uint16_t version = protocol_version) {
    std::string why;
    const DecodeStatus status = decode_bytes(type, payload, why, version);
    EXPECT_EQ(status, DecodeStatus::malformed);
    return why;
}

void put_f64_at(Bytes& b, std::size_t at, double v) {
    const auto bits = std::bit_cast<std::uint64_t>(v);
    for (int i = 0; i < 8; ++i) b[at + i] = static_cast<std::uint8_t>(bits >> (8 * i));
}

DatasetList sample_dataset_list() {
    DatasetList list;
    list.datasets.push_back(DatasetInfo{"ch2",
                                        DatasetKind::volume,
                                        {181, 217, 181},
                                        common::ScalarType::u8,
                                        {1, 1, 1},
                                        4,
                                        0,
                                        255,
                                        DisplayRange{0, 164}});
    DatasetInfo map{"brain \xc3\xbc"};
    map.kind = DatasetKind::map;
    map.map = {8, 128, 0.25, 3288};
    list.datasets.push_back(map);
    return list;
}

Opened sample_opened() {
    Opened o;
    o.dims = {181, 217, 181};
    o.padded = {192, 224, 192};
    o.levels = 4;
    o.spacing = {1, 1.5, 2};
    o.affine = {-1, 0, 0, 90, 0, 1.5, 0, -126, 0, 0, 2, -72};
    o.type = common::ScalarType::i16;
    o.coefficients = CoefficientType::i32;
    o.value_min = -1024;
    o.value_max = 3071;
    o.total_nodes = 1179000;
    o.approximation = {1, 2, 3, 4, 5, 250};
    o.display = DisplayRange{-1000.5, 1800};
    return o;
}

std::vector<Message> sample_messages() {
    return {
        Hello{1, 3, "fovea-client 0.1 \xe2\x9c\x93", "s3cr3t"},
        Welcome{1, "fovea-server", 1u << 20, 4096},
        ListDatasets{},
        sample_dataset_list(),
        Open{"ch2", {FoveaKind::voxel, {90, 108, 90}}, 8'000'000, 2.5, 0.5},
        sample_opened(),
        NodeBatch{3, 2, 100, BatchEncoding::quantized, 0.25, {9, 8, 7, 6, 5}},
        SetFovea{{FoveaKind::lon_lat, {-71.06, 42.36, 0}}},
        Pause{},
        Resume{},
        Close{},
        Done{123456789012ULL, 7},
        Error{ErrorCode::unknown_dataset, "no data set named 'x'"},
        MapOpened{-179.2, 18.9, 250.5, 7, 4096, 1234, {1, 2, 3, 4}},
        TileBatch{3, 2, 17, {9, 8, 7}},
        SetLimits{100'000'000, 6.5},
    };
}

Bytes all_sample_frames() {
    Bytes stream;
    for (const Message& m : sample_messages()) append_message(stream, m);
    return stream;
}

/// Drains every complete frame the decoder holds and decodes each.
void drain(FrameDecoder& d, std::vector<Message>& got) {
    Frame f;
    DecodeStatus s;
    while ((s = d.next(f)) == DecodeStatus::ok) {
        Message m;
        std::string why;
        ASSERT_EQ(decode_message(f, m, &why), DecodeStatus::ok) << why;
        EXPECT_EQ(message_type(m), f.type);
        got.push_back(std::move(m));
    }
    ASSERT_EQ(s, DecodeStatus::need_more);
}

Bytes header(const char magic[4], std::uint16_t version, std::uint16_t type, std::uint32_t length) {
    Bytes b(magic, magic + 4);
    ByteWriter w(b);
    w.u16(version);
    w.u16(type);
    w.u32(length);
    w.u32(0);
    return b;
}

// ---------------------------------------------------------------------------------------------
// Round trips

TEST(Messages, EveryTypeRoundTripsThroughAFrame) {
    const auto messages = sample_messages();
    ASSERT_EQ(messages.size(), 16u);
    for (const Message& m : messages) {
        FrameDecoder d;
        d.feed(frame_of(m));
        Frame f;
        ASSERT_EQ(d.next(f), DecodeStatus::ok);
        EXPECT_EQ(f.type, message_type(m));
        Message back;
        std::string why;
        ASSERT_EQ(decode_message(f, back, &why), DecodeStatus::ok)
            << message_type_name(f.type) << ": " << why;
        EXPECT_EQ(back, m) << message_type_name(f.type);
        EXPECT_EQ(d.buffered(), 0u);
    }
}

/// `m` as a version-1/2 peer gets it: no display range.
Message without_display_range(Message m) {
    if (auto* o = std::get_if<Opened>(&m)) o->display.reset();
    if (auto* l = std::get_if<DatasetList>(&m)) {
        for (auto& d : l->datasets) d.display.reset();
    }
    return m;
}

TEST(Messages, EveryTypeRoundTripsInEveryVersion) {
    for (std::uint16_t version = min_protocol_version; version <= protocol_version; ++version) {
        for (const Message& m : sample_messages()) {
            Message back;
            std::string why;
            ASSERT_EQ(
                decode_message(Frame{message_type(m), payload_of(m, version)}, back, &why, version),
                DecodeStatus::ok)
                << "v" << version << " " << message_type_name(message_type(m)) << ": " << why;
            EXPECT_EQ(back, version >= display_range_version ? m : without_display_range(m))
                << "v" << version << " " << message_type_name(message_type(m));
        }
    }
}

TEST(Messages, Versions1And2KeepTheirLayoutsAndVersion3AppendsTheDisplayRange) {
    // Opened before version 3: 175 bytes then the approximation (PROTOCOL.md §3.6), the same
    // bytes whatever display range the message holds.
    Opened o = sample_opened();
    const Bytes v1 = payload_of(o, 1), v2 = payload_of(o, 2), v3 = payload_of(o, 3);
    EXPECT_EQ(v1, v2);
    ASSERT_EQ(v2.size(), 175u + o.approximation.size());
    EXPECT_EQ(v2, payload_of(without_display_range(o), 2));
    // Version 3: the same bytes, then display_lo and display_hi.
    ASSERT_EQ(v3.size(), v2.size() + 16);
    EXPECT_TRUE(std::equal(v2.begin(), v2.end(), v3.begin()));
    Bytes tail;
    ByteWriter w(tail);
    w.f64(-1000.5);
    w.f64(1800);
    EXPECT_TRUE(std::equal(tail.begin(), tail.end(), v3.end() - 16));
    // A message built without one says the whole value range.
    o.display.reset();
    const Bytes full = payload_of(o, 3);
    tail.clear();
    w.f64(-1024);
    w.f64(3071);
    EXPECT_TRUE(std::equal(tail.begin(), tail.end(), full.end() - 16));

    // DatasetList: 57 bytes an entry plus its name before version 3, 73 from it, the display
    // range after value_max.
    const DatasetList list = sample_dataset_list();
    const std::size_t names = 3 + 8;  // "ch2", "brain ü"
    EXPECT_EQ(payload_of(list, 1), payload_of(list, 2));
    EXPECT_EQ(payload_of(list, 2).size(), 4 + 2 * 57 + names);
    EXPECT_EQ(payload_of(list, 3).size(), 4 + 2 * 73 + names);
    const Bytes l3 = payload_of(list, 3);
    double lo = 0, hi = 0;
    std::memcpy(&lo, &l3[4 + 57 + 3], 8);
    std::memcpy(&hi, &l3[4 + 57 + 3 + 8], 8);
    EXPECT_EQ(lo, 0);
    EXPECT_EQ(hi, 164);
}

TEST(Messages, EachVersionRefusesTheOthersLayout) {
    // A peer that decodes in the wrong version fails loudly, naming the field.
    EXPECT_EQ(why_of(MessageType::opened, payload_of(sample_opened(), 2), 3),
              "Opened.approximation: 6 bytes follow, too few for the 16 bytes of the fields "
              "after it");
    EXPECT_EQ(why_of(MessageType::opened, payload_of(sample_opened(), 3), 2),
              "Opened.approximation: length 6 but 22 bytes follow");
    // A version-2 reader takes the first entry's display range for the second entry's start.
    EXPECT_EQ(why_of(MessageType::dataset_list, payload_of(sample_dataset_list(), 3), 2),
              "DatasetList.datasets[1].dims: 0 is outside [1, 16384]");
}

TEST(Messages, RefusesADisplayRangeThatIsNotFiniteOrderedAndInsideTheValues) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    struct Case {
        DisplayRange d;
        const char* why;
    };
    const Case cases[] = {
        {{nan, 10}, "display_lo: nan is not finite"},
        {{0, inf}, "display_hi: inf is not finite"},
        {{-2000, 10}, "display_lo: -2000 is below value_min -1024"},
        {{0, 3072}, "display_hi: 3072 is above value_max 3071"},
        {{20, 10}, "display_lo: 20 is above display_hi 10"},
    };
    for (const Case& c : cases) {
        Opened o = sample_opened();
        o.display = c.d;
        EXPECT_EQ(why_of(MessageType::opened, payload_of(o)), std::string("Opened.") + c.why);
        DatasetList list = sample_dataset_list();
        list.datasets[0].value_min = -1024;
        list.datasets[0].value_max = 3071;
        list.datasets[0].display = c.d;
        EXPECT_EQ(why_of(MessageType::dataset_list, payload_of(list)),
                  std::string("DatasetList.datasets[0].") + c.why);
    }
    // One value (lo = hi) is a range: a constant volume has it.
    Opened o = sample_opened();
    o.display = DisplayRange{7, 7};
    std::string why;
    EXPECT_EQ(decode_bytes(MessageType::opened, payload_of(o), why), DecodeStatus::ok) << why;
}

TEST(Messages, AWorldMillimetreFoveaRoundTrips) {
    for (const Message& m : {Message{SetFovea{{FoveaKind::world_mm, {-12.5, 30.25, 7}}}},
                             Message{Open{"ch2", {FoveaKind::world_mm, {0, -18, 20}}, 0, 0, 0}}}) {
        FrameDecoder d;
        d.feed(frame_of(m));
        Frame f;
        ASSERT_EQ(d.next(f), DecodeStatus::ok);
        Message back;
        ASSERT_EQ(decode_message(f, back), DecodeStatus::ok);
        EXPECT_EQ(back, m);
    }
}

TEST(Messages, TypesHaveTheirFixedNumbersAndNames) {
    EXPECT_EQ(message_type(Hello{}), MessageType::hello);
    EXPECT_EQ(message_type(Error{}), MessageType::error);
    EXPECT_EQ(static_cast<int>(message_type(NodeBatch{})), 7);
    EXPECT_STREQ(message_type_name(MessageType::dataset_list), "DatasetList");
    EXPECT_STREQ(message_type_name(static_cast<MessageType>(99)), "unknown");
    EXPECT_TRUE(is_known_message_type(1));
    EXPECT_TRUE(is_known_message_type(13));
    EXPECT_TRUE(is_known_message_type(15));
    EXPECT_EQ(message_type(TileBatch{}), MessageType::tile_batch);
    EXPECT_FALSE(is_known_message_type(0));
    EXPECT_TRUE(is_known_message_type(16));
    EXPECT_FALSE(is_known_message_type(17));
}

TEST(Messages, ErrorKeepsAnUnknownCode) {
    const Error e{static_cast<ErrorCode>(999), "from the future"};
    Frame f{MessageType::error, payload_of(e)};
    Message back;
    ASSERT_EQ(decode_message(f, back), DecodeStatus::ok);
    EXPECT_EQ(std::get<Error>(back), e);
}

TEST(Messages, ErrorSentenceIsCutToTheLimitAndMadeValidUtf8) {
    // 4095 ASCII bytes then a 2-byte character: the cut may not split it.
    std::string long_text(4095, 'a');
    long_text += "\xc3\xa9 and more";
    Frame f{MessageType::error, payload_of(Error{ErrorCode::internal, long_text})};
    Message back;
    ASSERT_EQ(decode_message(f, back), DecodeStatus::ok);
    EXPECT_EQ(std::get<Error>(back).sentence, std::string(4095, 'a'));

    Frame g{MessageType::error, payload_of(Error{ErrorCode::internal, "bad \xff byte"})};
    ASSERT_EQ(decode_message(g, back), DecodeStatus::ok);
    EXPECT_EQ(std::get<Error>(back).sentence, "bad ? byte");
}

TEST(Messages, VersionNegotiationPicksTheCommonVersion) {
    // This build speaks 1, 2 and 3 (PROTOCOL.md §7.2): the highest version both speak, or none.
    EXPECT_EQ(protocol_version, 3);
    EXPECT_EQ(negotiate_version(Hello{1, 1, "c", ""}), std::optional<std::uint16_t>(1));
    EXPECT_EQ(negotiate_version(Hello{1, 2, "c", ""}), std::optional<std::uint16_t>(2));
    EXPECT_EQ(negotiate_version(Hello{2, 2, "c", ""}), std::optional<std::uint16_t>(2));
    EXPECT_EQ(negotiate_version(Hello{1, 3, "c", ""}), std::optional<std::uint16_t>(3));
    EXPECT_EQ(negotiate_version(Hello{1, 5, "c", ""}), std::optional<std::uint16_t>(3));
    EXPECT_EQ(negotiate_version(Hello{3, 5, "c", ""}), std::optional<std::uint16_t>(3));
    EXPECT_EQ(negotiate_version(Hello{4, 5, "c", ""}), std::nullopt);
    EXPECT_EQ(negotiate_version(Hello{0, 0, "c", ""}), std::nullopt);
    // The client's side of the same rule: it offers all it speaks and takes nothing else.
    const Hello offered = make_hello("c", "t");
    EXPECT_EQ(offered, (Hello{min_protocol_version, protocol_version, "c", "t"}));
    for (std::uint32_t v = 0; v <= 0xffff; ++v) {
        const auto version = static_cast<std::uint16_t>(v);
        EXPECT_EQ(speaks_version(version), negotiate_version(Hello{version, version, "c", ""}) ==
                                               std::optional<std::uint16_t>(version))
            << v;
    }
    EXPECT_EQ(version_refusal(Hello{4, 5, "c", ""}),
              "the client speaks versions 4–5, this server speaks 1–3");
    EXPECT_EQ(welcome_refusal(9), "the server chose protocol version 9, which this client did "
                                  "not offer (it speaks 1–3)");
}

TEST(Messages, DecodeFailuresMapToTheirWireCodes) {
    EXPECT_EQ(error_code_for(DecodeStatus::bad_magic), ErrorCode::malformed_frame);
    EXPECT_EQ(error_code_for(DecodeStatus::bad_version), ErrorCode::unsupported_version);
    EXPECT_EQ(error_code_for(DecodeStatus::too_large), ErrorCode::frame_too_large);
    EXPECT_EQ(error_code_for(DecodeStatus::bad_checksum), ErrorCode::bad_checksum);
    EXPECT_EQ(error_code_for(DecodeStatus::unknown_type), ErrorCode::unknown_message);
    EXPECT_EQ(error_code_for(DecodeStatus::malformed), ErrorCode::malformed_frame);
    EXPECT_EQ(error_code_for(DecodeStatus::need_more), ErrorCode::malformed_frame);
    EXPECT_STREQ(to_string(DecodeStatus::bad_checksum), "bad_checksum");
}

// ---------------------------------------------------------------------------------------------
// The frame decoder

TEST(FrameDecoder, DecodesAStreamFedByteByByte) {
    const Bytes stream = all_sample_frames();
    FrameDecoder d;
    std::vector<Message> got;
    for (std::uint8_t b : stream) {
        d.feed(std::span<const std::uint8_t>(&b, 1));
        drain(d, got);
    }
    EXPECT_EQ(got, sample_messages());
    EXPECT_EQ(d.buffered(), 0u);
}

TEST(FrameDecoder, DecodesSeveralFramesFedInOneChunk) {
    FrameDecoder d;
    d.feed(all_sample_frames());
    std::vector<Message> got;
    drain(d, got);
    EXPECT_EQ(got, sample_messages());
    EXPECT_EQ(d.buffered(), 0u);
}

TEST(FrameDecoder, KeepsOnlyTheUnreadTailOverALongStream) {
    // 2000 frames in 777-byte chunks: what stays buffered is never more than a chunk plus the
    // unread part of one frame.
    Bytes stream;
    for (int i = 0; i < 2000; ++i) append_message(stream, Done{std::uint64_t(i), 1});
    const std::size_t frame_size = stream.size() / 2000;
    FrameDecoder d;
    std::vector<Message> got;
    for (std::size_t at = 0; at < stream.size(); at += 777) {
        const std::size_t n = std::min<std::size_t>(777, stream.size() - at);
        d.feed(std::span<const std::uint8_t>(stream).subspan(at, n));
        EXPECT_LE(d.buffered(), 777 + frame_size);
        drain(d, got);
        EXPECT_LT(d.buffered(), frame_size);
    }
    ASSERT_EQ(got.size(), 2000u);
    EXPECT_EQ(std::get<Done>(got.back()).nodes_sent, 1999u);
}

TEST(FrameDecoder, RefusesBadMagicAtTheFirstByte) {
    FrameDecoder d;
    const std::uint8_t x = 'X';
    d.feed(std::span<const std::uint8_t>(&x, 1));
    Frame f;
    EXPECT_EQ(d.next(f), DecodeStatus::bad_magic);
    // A failed decoder stays failed, whatever comes next.
    d.feed(frame_of(Pause{}));
    EXPECT_EQ(d.next(f), DecodeStatus::bad_magic);
}

TEST(FrameDecoder, RefusesAnotherFrameVersion) {
    FrameDecoder d;
    const Bytes h = header("FVEA", 2, 9, 0);
    d.feed(std::span<const std::uint8_t>(h).first(6));
    Frame f;
    EXPECT_EQ(d.next(f), DecodeStatus::bad_version);
}

TEST(FrameDecoder, RefusesLengthAboveLimitBeforeThePayloadArrives) {
    {
        FrameDecoder d;
        d.feed(header("FVEA", 1, 7, max_payload_bytes + 1));
        Frame f;
        EXPECT_EQ(d.next(f), DecodeStatus::too_large);
    }
    {
        // A smaller limit of the decoder's own: 1024 passes, 1025 does not.
        FrameDecoder d(1024);
        Bytes ok;
        append_frame(ok, MessageType::node_batch, Bytes(1024, 0));
        d.feed(ok);
        Frame f;
        EXPECT_EQ(d.next(f), DecodeStatus::ok);
        d.feed(std::span<const std::uint8_t>(header("FVEA", 1, 7, 1025)).first(12));
        EXPECT_EQ(d.next(f), DecodeStatus::too_large);
    }
}

TEST(FrameDecoder, WaitsForeverOnATruncatedPayload) {
    Bytes frame = frame_of(Open{"ch2", {}, 0, 0, 0});
    frame.pop_back();
    FrameDecoder d;
    d.feed(frame);
    Frame f;
    for (int i = 0; i < 3; ++i) EXPECT_EQ(d.next(f), DecodeStatus::need_more);
    EXPECT_EQ(d.buffered(), frame.size());
}

TEST(FrameDecoder, RefusesChecksumMismatch) {
    Bytes frame = frame_of(Done{5, 6});
    frame[frame_header_bytes + 2] ^= 0x10;
    FrameDecoder d;
    d.feed(frame);
    Frame f;
    EXPECT_EQ(d.next(f), DecodeStatus::bad_checksum);
}

TEST(FrameDecoder, RefusesUnknownMessageType) {
    for (std::uint16_t type : {std::uint16_t{0}, std::uint16_t{17}, std::uint16_t{0xffff}}) {
        Bytes frame;
        append_frame(frame, static_cast<MessageType>(type), {});
        FrameDecoder d;
        d.feed(frame);
        Frame f;
        EXPECT_EQ(d.next(f), DecodeStatus::unknown_type) << type;
    }
}

TEST(FrameDecoder, DecodeFrameReportsWhatItConsumed) {
    const Bytes stream = all_sample_frames();
    Frame f;
    std::size_t consumed = 0;
    ASSERT_EQ(decode_frame(stream, max_payload_bytes, f, consumed), DecodeStatus::ok);
    EXPECT_EQ(f.type, MessageType::hello);
    EXPECT_EQ(consumed, frame_of(sample_messages()[0]).size());
    EXPECT_EQ(decode_frame(std::span<const std::uint8_t>(stream).first(3), max_payload_bytes, f,
                           consumed),
              DecodeStatus::need_more);
}

// ---------------------------------------------------------------------------------------------
// Malformed payloads

// MapOpened and TileBatch by hand (§3.12–3.13): what the encoders never write.
Bytes hand_map_opened(double side_deg, std::uint32_t topology_bytes, std::size_t follow) {
    test::HandBytes m;
    m.f64(-180).f64(-90).f64(side_deg).u8(4).u32(256).u32(1).u32(topology_bytes);
    for (std::size_t i = 0; i < follow; ++i) m.u8(0);
    return m.data();
}

TEST(MessagesHostile, AWholeTurnOfLongitudeIsAValidMapSide) {
    std::string why;
    EXPECT_EQ(decode_bytes(MessageType::map_opened, hand_map_opened(360, 0, 0), why),
              DecodeStatus::ok)
        << why;
    // One step past it is refused, and the refusal shows the value exactly, not "360".
    EXPECT_EQ(why_of(MessageType::map_opened, hand_map_opened(std::nextafter(360.0, 361.0), 0, 0)),
              "MapOpened.side_deg: 360.00000000000006 is not in (0, 360]");
    EXPECT_EQ(why_of(MessageType::map_opened, hand_map_opened(0, 0, 0)),
              "MapOpened.side_deg: 0 is not in (0, 360]");
}

TEST(MessagesHostile, RefusesMapLengthsThatDoNotMatchOrOverflow) {
    // A u32 length of 2^32 − 1 must not wrap an offset: it is simply not the bytes that follow.
    EXPECT_EQ(why_of(MessageType::map_opened, hand_map_opened(10, 0xffffffffu, 3)),
              "MapOpened.topology: length 4294967295 but 3 bytes follow");
    Bytes cut = hand_map_opened(10, 0, 0);
    cut.resize(30);
    EXPECT_NE(why_of(MessageType::map_opened, cut).find("MapOpened.total_tiles: payload ends"),
              std::string::npos);
    test::HandBytes t;
    t.u32(1).u32(1).u32(0xffffffffu).u32(0);
    EXPECT_EQ(why_of(MessageType::tile_batch, t.data()),
              "TileBatch.tile_count: 4294967295 is over the 4096 limit");
    test::HandBytes l;
    l.u32(1).u32(1).u32(1).u32(0xfffffff0u).u8(0);
    EXPECT_EQ(why_of(MessageType::tile_batch, l.data()),
              "TileBatch.payload: length 4294967280 but 1 bytes follow");
}

TEST(MessagesHostile, RefusesANodeBatchCountOverTheLimit) {
    test::HandBytes b;
    b.u32(1).u32(1).u32(0xffffffffu).u8(0).f64(0).u32(0);
    EXPECT_EQ(why_of(MessageType::node_batch, b.data()),
              "NodeBatch.node_count: 4294967295 is over the 65536 limit");
}

TEST(Messages, RefusesATrailingByte) {
    Bytes p = payload_of(Done{1, 2});
    p.push_back(0);
    EXPECT_EQ(why_of(MessageType::done, p), "Done: 1 byte left after the last field");
}

TEST(Messages, RefusesAShortPayload) {
    Bytes p = payload_of(Open{"ch2", {}, 0, 0, 0});
    p.resize(5);  // u16 length + "ch2": the fovea kind is missing
    EXPECT_EQ(why_of(MessageType::open, p),
              "Open.fovea.kind: payload ends early: 1 byte needed at byte 5, 0 left");
    p = payload_of(Done{1, 2});
    p.resize(10);
    EXPECT_EQ(why_of(MessageType::done, p),
              "Done.complete_rate: payload ends early: 4 bytes needed at byte 8, 2 left");
}

TEST(Messages, RefusesAStringOverTheLimit) {
    Bytes p;
    ByteWriter w(p);
    w.u16(1);
    w.u16(1);
    w.u16(5000);
    p.resize(p.size() + 5000, 'a');
    w.u16(0);
    EXPECT_EQ(why_of(MessageType::hello, p),
              "Hello.client_name: 5000 bytes is over the 4096-byte limit");
}

TEST(Messages, RefusesAStringThatIsNotUtf8) {
    EXPECT_EQ(why_of(MessageType::hello, payload_of(Hello{1, 1, "ab\xc0\xaf", ""})),
              "Hello.client_name: not valid UTF-8 (byte 2)");
    EXPECT_EQ(why_of(MessageType::hello, payload_of(Hello{1, 1, "x", "\xed\xa0\x80"})),
              "Hello.token: not valid UTF-8 (byte 0)");
}

TEST(Messages, RefusesHelloVersionsOutOfOrder) {
    EXPECT_EQ(why_of(MessageType::hello, payload_of(Hello{3, 2, "c", ""})),
              "Hello.min_version: 3 is above max_version 2");
    EXPECT_EQ(why_of(MessageType::hello, payload_of(Hello{0, 2, "c", ""})),
              "Hello.min_version: 0 is not a protocol version");
}

TEST(Messages, RefusesWelcomeLimitsOutsideTheProtocol) {
    EXPECT_EQ(why_of(MessageType::welcome, payload_of(Welcome{1, "s", 100, 10})),
              "Welcome.max_payload_bytes: 100 is outside [65536, 16777216]");
    EXPECT_EQ(why_of(MessageType::welcome, payload_of(Welcome{1, "s", 1u << 20, 70000})),
              "Welcome.max_batch_nodes: 70000 is over the 65536 limit");
}

TEST(Messages, RefusesNanSpacing) {
    DatasetList list = sample_dataset_list();
    list.datasets[1].map.finest_tile_deg = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(why_of(MessageType::dataset_list, payload_of(list)),
              "DatasetList.datasets[1].spacing: nan is not finite");
    Opened o = sample_opened();
    o.spacing[0] = -1;
    EXPECT_EQ(why_of(MessageType::opened, payload_of(o)), "Opened.spacing: -1 is not positive");
    o = sample_opened();
    o.affine[5] = std::numeric_limits<double>::infinity();
    EXPECT_EQ(why_of(MessageType::opened, payload_of(o)), "Opened.affine: inf is not finite");
}

TEST(Messages, AMapsFactsRideInTheVolumeSlotsAsProtocolSectionThreeFourSays) {
    DatasetList list;
    DatasetInfo map{"counties"};
    map.kind = DatasetKind::map;
    map.map = {8, 128, 0.25, 3288};
    list.datasets.push_back(map);
    // The entry as a volume would be written: dims (128, 128, 1), u8, spacing (0.25, 0.25, 1),
    // levels 8, values [0, 3288] and, from version 3, the display range [0, 3288].
    for (const std::uint16_t version : {1, 2, 3}) {
        Bytes expected;
        ByteWriter w(expected);
        w.u32(1);
        w.str("counties");
        w.u8(1);
        for (std::uint32_t side : {128, 128, 1}) w.u32(side);
        w.u8(0);
        for (double s : {0.25, 0.25, 1.0}) w.f64(s);
        w.u8(8);
        w.f64(0);
        w.f64(3288);
        if (version >= 3) {
            w.f64(0);
            w.f64(3288);
        }
        EXPECT_EQ(payload_of(list, version), expected) << "version " << version;
        Frame f{MessageType::dataset_list, expected};
        Message m;
        ASSERT_EQ(decode_message(f, m, nullptr, version), DecodeStatus::ok);
        EXPECT_EQ(std::get<DatasetList>(m), list) << "the volume fields stay at their defaults";
    }
    // A feature count that is not a count is refused, naming the slot it rides in.
    for (const double bad : {0.5, 1e7}) {
        Bytes p = payload_of(list);
        put_f64_at(p, 4 + 2 + 8 + 1 + 12 + 1 + 24 + 1 + 8, bad);
        put_f64_at(p, p.size() - 8, bad);
        EXPECT_NE(why_of(MessageType::dataset_list, p)
                      .find("DatasetList.datasets[0].value_max: a map's feature count"),
                  std::string::npos)
            << why_of(MessageType::dataset_list, p);
    }
}

TEST(Messages, RefusesZeroAndOversizedDims) {
    DatasetList list = sample_dataset_list();
    list.datasets[0].dims = {181, 0, 181};
    EXPECT_EQ(why_of(MessageType::dataset_list, payload_of(list)),
              "DatasetList.datasets[0].dims: 0 is outside [1, 16384]");
    Opened o = sample_opened();
    o.dims = {16385, 1, 1};
    EXPECT_EQ(why_of(MessageType::opened, payload_of(o)),
              "Opened.dims: 16385 is outside [1, 16384]");
    o.dims = {16384, 16384, 16};
    EXPECT_EQ(why_of(MessageType::opened, payload_of(o)),
              "Opened.dims: 4294967296 voxels is over the 2147483648 limit");
}

TEST(Messages, RefusesUnknownKindsTypesAndEncodings) {
    Bytes p = payload_of(Open{"ch2", {}, 0, 0, 0});
    p[5] = 7;
    EXPECT_EQ(why_of(MessageType::open, p), "Open.fovea.kind: 7 is not a known fovea kind");

    p = payload_of(SetFovea{});
    p[0] = 3;
    EXPECT_EQ(why_of(MessageType::set_fovea, p),
              "SetFovea.fovea.kind: 3 is not a known fovea kind");

    p = payload_of(sample_dataset_list());
    p[4 + 2 + 3] = 2;  // count, then the first name "ch2", then its kind
    EXPECT_EQ(why_of(MessageType::dataset_list, p),
              "DatasetList.datasets[0].kind: 2 is not a known data set kind");
    p = payload_of(sample_dataset_list());
    p[4 + 2 + 3 + 1 + 12] = 4;  // the first entry's scalar type
    EXPECT_EQ(why_of(MessageType::dataset_list, p),
              "DatasetList.datasets[0].type: 4 is not a known scalar type");

    p = payload_of(NodeBatch{1, 0, 1, BatchEncoding::lossless, 0, {1}});
    p[12] = 4;
    EXPECT_EQ(why_of(MessageType::node_batch, p),
              "NodeBatch.encoding: 4 is not a known batch encoding");
    // The modelled encodings (version 2) take a step exactly when quantized.
    p[12] = 2;
    std::string why;
    EXPECT_EQ(decode_bytes(MessageType::node_batch, p, why), DecodeStatus::ok) << why;
    p[12] = 3;
    EXPECT_EQ(why_of(MessageType::node_batch, p),
              "NodeBatch.quantization_step: 0 is not positive in a quantized batch");
    p = payload_of(NodeBatch{1, 0, 1, BatchEncoding::modelled_quantized, 0.5, {1}});
    EXPECT_EQ(decode_bytes(MessageType::node_batch, p, why), DecodeStatus::ok) << why;
    p[12] = 2;
    EXPECT_EQ(why_of(MessageType::node_batch, p),
              "NodeBatch.quantization_step: 0.5 is not 0 in a lossless batch");
}

TEST(Messages, RefusesOutOfDomainOpenFields) {
    Bytes p = payload_of(Open{"ch2", {}, 0, 0, 0});
    const std::size_t stop_rate_at = 2 + 3 + 1 + 24 + 8;
    put_f64_at(p, stop_rate_at, -1);
    EXPECT_EQ(why_of(MessageType::open, p), "Open.stop_rate: -1 is negative");
    p = payload_of(Open{"ch2", {}, 0, 0, std::numeric_limits<double>::quiet_NaN()});
    EXPECT_EQ(why_of(MessageType::open, p), "Open.quantization_step: nan is not finite");
    p = payload_of(Open{"ch2", {FoveaKind::voxel, {1, INFINITY, 2}}, 0, 0, 0});
    EXPECT_EQ(why_of(MessageType::open, p), "Open.fovea.value: inf is not finite");
}

TEST(Messages, RefusesNonEmptyPayloadsOfEmptyMessages) {
    EXPECT_EQ(why_of(MessageType::pause, Bytes{0}), "Pause: payload must be empty, got 1 byte");
    EXPECT_EQ(why_of(MessageType::close, Bytes{1, 2}), "Close: payload must be empty, got 2 bytes");
    EXPECT_EQ(why_of(MessageType::list_datasets, Bytes{0}),
              "ListDatasets: payload must be empty, got 1 byte");
}

TEST(Messages, RefusesABatchWhoseLengthIsNotTheRest) {
    Bytes p = payload_of(NodeBatch{1, 0, 1, BatchEncoding::lossless, 0, {1, 2, 3}});
    p.pop_back();
    EXPECT_EQ(why_of(MessageType::node_batch, p), "NodeBatch.payload: length 3 but 2 bytes follow");
    p = payload_of(NodeBatch{1, 0, 1, BatchEncoding::lossless, 0.5, {1}});
    EXPECT_EQ(why_of(MessageType::node_batch, p),
              "NodeBatch.quantization_step: 0.5 is not 0 in a lossless batch");
    p = payload_of(NodeBatch{1, 0, 1, BatchEncoding::quantized, 0, {1}});
    EXPECT_EQ(why_of(MessageType::node_batch, p),
              "NodeBatch.quantization_step: 0 is not positive in a quantized batch");
    p = payload_of(NodeBatch{1, 0, 70000, BatchEncoding::lossless, 0, {1}});
    EXPECT_EQ(why_of(MessageType::node_batch, p),
              "NodeBatch.node_count: 70000 is over the 65536 limit");
}

TEST(Messages, RefusesADatasetCountBeforeReservingIt) {
    Bytes p;
    ByteWriter(p).u32(0xffffffffu);
    EXPECT_EQ(why_of(MessageType::dataset_list, p),
              "DatasetList.count: 4294967295 is over the 4096 limit");
    p.clear();
    ByteWriter(p).u32(4000);
    p.resize(p.size() + 10);
    EXPECT_EQ(why_of(MessageType::dataset_list, p),
              "DatasetList.count: 4000 entries cannot fit in the 10 bytes that follow");
}

TEST(Messages, RefusesAnOpenedGridThatDoesNotAgreeWithItself) {
    Opened o = sample_opened();
    o.padded = {192, 224, 200};
    EXPECT_EQ(why_of(MessageType::opened, payload_of(o)),
              "Opened.padded: 200 is not dims 181 rounded up to a multiple of 2^4 (192)");
    o = sample_opened();
    o.coefficients = CoefficientType::f32;
    EXPECT_EQ(why_of(MessageType::opened, payload_of(o)),
              "Opened.coefficients: f32 does not match scalar type i16");
    o = sample_opened();
    o.total_nodes = 1179361;
    EXPECT_EQ(why_of(MessageType::opened, payload_of(o)),
              "Opened.total_nodes: 1179361 is more than the 1179360 nodes of the grid");
    o = sample_opened();
    o.levels = 15;
    EXPECT_EQ(why_of(MessageType::opened, payload_of(o)),
              "Opened.levels: 15 is above the 14-level limit");
    o = sample_opened();
    o.levels = 0;
    o.padded = o.dims;
    o.total_nodes = 0;
    EXPECT_EQ(why_of(MessageType::opened, payload_of(o)),
              "Opened.levels: 0 leaves an approximation of 7109137 cells, over the 4194304 limit");
    o = sample_opened();
    o.value_min = 5000;
    EXPECT_EQ(why_of(MessageType::opened, payload_of(o)),
              "Opened.value_min: 5000 is above value_max 3071");
}

TEST(Messages, RefusesAFrameOfAnUnknownTypeHandedToDecode) {
    Frame f{static_cast<MessageType>(40), {}};
    Message m;
    std::string why;
    EXPECT_EQ(decode_message(f, m, &why), DecodeStatus::unknown_type);
    EXPECT_EQ(why, "frame: message type 40 is unknown");
}

// ---------------------------------------------------------------------------------------------
// Fuzz-style: random bytes and mutated frames never crash any decoder.

/// Runs every decoder the bytes can reach: frames, messages, and a batch's node block.
void decode_everything(std::span<const std::uint8_t> bytes, const common::WaveletLayout& layout) {
    FrameDecoder d(1 << 20);
    d.feed(bytes);
    Frame f;
    while (d.next(f) == DecodeStatus::ok) {
        Message m;
        std::string why;
        if (decode_message(f, m, &why) != DecodeStatus::ok) {
            EXPECT_FALSE(why.empty());
            continue;
        }
        if (const auto* batch = std::get_if<NodeBatch>(&m)) {
            NodeBlock<std::int32_t> block;
            if (decode_node_block(batch->payload, batch->node_count, layout,
                                  batch->quantization_step, block, &why) == DecodeStatus::ok) {
                EXPECT_EQ(block.keys.size(), batch->node_count);
            }
        }
    }
}

TEST(Fuzz, RandomBytesAndMutatedFramesNeverCrashTheDecoders) {
    std::mt19937 rng(12345);
    const common::WaveletLayout layout({40, 33, 20}, 3);

    // Valid frames to mutate, including NodeBatch frames with real node blocks.
    std::vector<Bytes> seeds;
    for (const Message& m : sample_messages()) seeds.push_back(frame_of(m));
    std::vector<common::NodeKey> keys;
    std::vector<std::int32_t> coefficients;
    for (int level = 0; level < 3; ++level) {
        const common::Dims3 n = layout.nodes(level);
        for (std::int64_t i = 0; i < std::min<std::int64_t>(n[0] * n[1] * n[2], 40); ++i) {
            keys.push_back({level, {i % n[0], (i / n[0]) % n[1], i / (n[0] * n[1])}});
        }
    }
    for (std::size_t i = 0; i < 7 * keys.size(); ++i) coefficients.push_back(int(rng() % 64) - 32);
    const Bytes block = encode_node_block<std::int32_t>(keys, coefficients, 0, 1);
    seeds.push_back(frame_of(NodeBatch{1, 0, static_cast<std::uint32_t>(keys.size()),
                                       BatchEncoding::lossless, 0, block}));
    Bytes raw_block;
    ASSERT_EQ(zstd_decompress(block, 1 << 20, raw_block), DecodeStatus::ok);

    for (int round = 0; round < 2000; ++round) {
        // Random bytes, half of them behind a valid magic and version to reach further.
        Bytes junk(rng() % 300);
        for (auto& b : junk) b = static_cast<std::uint8_t>(rng());
        if (round % 2 == 0 && junk.size() >= 6) {
            std::copy(frame_magic.begin(), frame_magic.end(), junk.begin());
            junk[4] = 1;
            junk[5] = 0;
        }
        decode_everything(junk, layout);
        NodeBlock<float> fblock;
        decode_node_block<float>(junk, 10, layout, 0, fblock);
    }
    for (int round = 0; round < 2000; ++round) {
        const Bytes& seed = seeds[rng() % seeds.size()];
        Bytes payload(seed.begin() + frame_header_bytes, seed.end());
        // Flip, overwrite, truncate or extend; then re-frame with a good CRC half the time, so
        // the payload decoders see the damage too.
        const int edits = 1 + int(rng() % 4);
        for (int e = 0; e < edits; ++e) {
            const unsigned kind = rng() % 4;
            if (kind == 0 && !payload.empty()) payload[rng() % payload.size()] ^= 1u << (rng() % 8);
            if (kind == 1 && !payload.empty())
                payload[rng() % payload.size()] = std::uint8_t(rng());
            if (kind == 2 && !payload.empty()) payload.resize(rng() % payload.size());
            if (kind == 3) payload.insert(payload.begin() + (rng() % (payload.size() + 1)), rng());
        }
        Bytes frame;
        if (round % 2 == 0) {
            append_frame(frame, static_cast<MessageType>(seed[6] | seed[7] << 8), payload);
        } else {
            // The seed's header, CRC and all, over the damaged payload.
            frame.resize(frame_header_bytes + payload.size());
            std::copy_n(seed.data(), frame_header_bytes, frame.data());
            std::copy(payload.begin(), payload.end(), frame.begin() + frame_header_bytes);
            frame[rng() % frame.size()] ^= std::uint8_t(rng());
        }
        decode_everything(frame, layout);

        // The node-block parser behind zstd: mutate the raw block and recompress it.
        Bytes raw = raw_block;
        for (int e = 0; e < edits; ++e) {
            if (rng() % 3 == 0) {
                raw.resize(rng() % (raw.size() + 1));
            } else if (!raw.empty()) {
                raw[rng() % raw.size()] = std::uint8_t(rng());
            }
        }
        NodeBlock<std::int32_t> out;
        std::string why;
        const DecodeStatus s = decode_node_block<std::int32_t>(
            zstd_compress(raw, 1), static_cast<std::uint32_t>(keys.size()), layout, 0, out, &why);
        if (s != DecodeStatus::ok) {
            EXPECT_FALSE(why.empty());
        }
    }
}

}  // namespace
}  // namespace fovea::proto
