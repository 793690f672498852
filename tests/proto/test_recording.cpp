// The .fvs recording format (proto/recording.hpp, PROTOCOL.md §6): round trip, clean end,
// truncation reported at the start of the cut record, and damaged headers and frames.

#include <gtest/gtest.h>

#include <vector>

#include "proto/byte_io.hpp"
#include "proto/recording.hpp"
#include "proto/wire.hpp"

namespace fovea::proto {
namespace {

using Bytes = std::vector<std::uint8_t>;

struct Sample {
    Bytes bytes;
    std::vector<std::size_t> record_starts;
    std::vector<Message> messages;
};

/// A recording of three frames, with where each record starts.
Sample sample_recording() {
    Sample s;
    s.messages = {Welcome{1, "fovea-server", 1u << 20, 4096},
                  NodeBatch{1, 0, 3, BatchEncoding::lossless, 0, Bytes(300, 7)}, Done{3, 1}};
    append_recording_header(s.bytes, 1'700'000'000'000'000ULL);
    std::uint64_t t = 0;
    for (const Message& m : s.messages) {
        Bytes frame;
        append_message(frame, m);
        s.record_starts.push_back(s.bytes.size());
        append_recording_record(s.bytes, t, frame);
        t += 1500;
    }
    return s;
}

TEST(Recording, RoundTripsFramesWithTheirArrivalTimes) {
    const Sample s = sample_recording();
    RecordingReader reader(s.bytes);
    ASSERT_EQ(reader.status(), DecodeStatus::ok);
    EXPECT_EQ(reader.start_unix_us(), 1'700'000'000'000'000ULL);
    RecordedFrame r;
    for (std::size_t i = 0; i < s.messages.size(); ++i) {
        ASSERT_TRUE(reader.next(r)) << reader.stop_reason();
        EXPECT_EQ(r.arrival_us, 1500 * i);
        Message m;
        ASSERT_EQ(decode_message(r.frame, m), DecodeStatus::ok);
        EXPECT_EQ(m, s.messages[i]);
    }
    EXPECT_FALSE(reader.next(r));
    EXPECT_EQ(reader.status(), DecodeStatus::ok);
    EXPECT_EQ(reader.offset(), s.bytes.size());
    EXPECT_EQ(reader.stop_reason(), "");
}

TEST(Recording, HeaderAloneIsAnEmptyRecording) {
    Bytes bytes;
    append_recording_header(bytes, 42);
    ASSERT_EQ(bytes.size(), recording_header_bytes);
    RecordingReader reader(bytes);
    RecordedFrame r;
    EXPECT_EQ(reader.status(), DecodeStatus::ok);
    EXPECT_EQ(reader.start_unix_us(), 42u);
    EXPECT_FALSE(reader.next(r));
    EXPECT_EQ(reader.status(), DecodeStatus::ok);
}

TEST(Recording, TruncatedLastRecordReportsNeedMoreAtItsStart) {
    const Sample s = sample_recording();
    const std::size_t last = s.record_starts.back();
    // Cut inside the frame's payload, inside its header, and inside the arrival time.
    for (std::size_t cut : {s.bytes.size() - 1, last + 8 + 5, last + 3}) {
        const Bytes bytes(s.bytes.begin(), s.bytes.begin() + cut);
        RecordingReader reader(bytes);
        RecordedFrame r;
        EXPECT_TRUE(reader.next(r));
        EXPECT_TRUE(reader.next(r));
        EXPECT_FALSE(reader.next(r));
        EXPECT_EQ(reader.status(), DecodeStatus::need_more) << cut;
        EXPECT_EQ(reader.offset(), last);
        EXPECT_EQ(reader.stop_reason(), "recording ends inside record 3 at byte " +
                                            std::to_string(last) + " (truncated)");
        EXPECT_FALSE(reader.next(r));  // stays stopped
    }
}

TEST(Recording, RefusesBadMagicVersionAndShortHeader) {
    Bytes bytes;
    append_recording_header(bytes, 0);
    Bytes bad = bytes;
    bad[0] = 'X';
    RecordingReader magic(bad);
    EXPECT_EQ(magic.status(), DecodeStatus::bad_magic);
    EXPECT_EQ(magic.stop_reason(), "not a recording: the file does not start with \"FVSR\"");
    RecordedFrame r;
    EXPECT_FALSE(magic.next(r));

    bad = bytes;
    bad[4] = 3;
    RecordingReader version(bad);
    EXPECT_EQ(version.status(), DecodeStatus::bad_version);
    EXPECT_EQ(version.stop_reason(),
              "recording version 3 is not supported (this reader knows 1 and 2)");

    RecordingReader short_header(std::span<const std::uint8_t>(bytes).first(10));
    EXPECT_EQ(short_header.status(), DecodeStatus::need_more);
    EXPECT_EQ(short_header.stop_reason(),
              "recording is 10 bytes, shorter than its 16-byte header (truncated)");

    bad = bytes;
    bad[6] = 1;
    RecordingReader reserved(bad);
    EXPECT_EQ(reserved.status(), DecodeStatus::malformed);
    EXPECT_EQ(reserved.stop_reason(), "recording header: the reserved field is not 0 (malformed)");
}

TEST(Recording, StopsAtADamagedFrameAndSaysWhere) {
    Sample s = sample_recording();
    const std::size_t second = s.record_starts[1];
    s.bytes[second + 8 + frame_header_bytes + 10] ^= 0xff;  // inside the second payload
    RecordingReader reader(s.bytes);
    RecordedFrame r;
    EXPECT_TRUE(reader.next(r));
    EXPECT_FALSE(reader.next(r));
    EXPECT_EQ(reader.status(), DecodeStatus::bad_checksum);
    EXPECT_EQ(reader.offset(), second);
    EXPECT_EQ(reader.stop_reason(),
              "record 2 at byte " + std::to_string(second) + ": bad_checksum");
}

TEST(Recording, RefusesAFrameOverTheReadersLimit) {
    const Sample s = sample_recording();
    RecordingReader reader(s.bytes, 100);  // the NodeBatch payload is larger
    RecordedFrame r;
    EXPECT_TRUE(reader.next(r));
    EXPECT_FALSE(reader.next(r));
    EXPECT_EQ(reader.status(), DecodeStatus::too_large);
    EXPECT_EQ(reader.offset(), s.record_starts[1]);
}

// The sample with a cut after its second frame record, written (as the client does) after
// the third, and a marker kind this reader does not know before the end.
Sample sample_with_cut(Bytes* cut_bytes = nullptr) {
    Sample s = sample_recording();
    s.record_starts.push_back(s.bytes.size());
    Bytes cut;
    append_recording_cut(cut, 4200, 2);
    s.bytes.insert(s.bytes.end(), cut.begin(), cut.end());
    if (cut_bytes) *cut_bytes = cut;
    return s;
}

TEST(Recording, ACutMarkerSaysHowManyFrameRecordsItsFrameHolds) {
    Sample s = sample_with_cut();
    ByteWriter w(s.bytes);
    w.u64(5000 | recording_marker_flag);
    w.u16(77);  // unknown kind: skipped
    w.u16(3);
    w.bytes(std::array<std::uint8_t, 3>{1, 2, 3});
    RecordingReader reader(s.bytes);
    EXPECT_EQ(reader.version(), 2);
    RecordedFrame r;
    for (int i = 0; i < 3; ++i) {
        ASSERT_TRUE(reader.next(r)) << reader.stop_reason();
        EXPECT_EQ(r.kind, RecordKind::frame);
    }
    ASSERT_TRUE(reader.next(r)) << reader.stop_reason();
    EXPECT_EQ(r.kind, RecordKind::cut);
    EXPECT_EQ(r.arrival_us, 4200u);
    EXPECT_EQ(r.cut_frame_records, 2u);
    EXPECT_TRUE(r.frame.payload.empty());
    EXPECT_FALSE(reader.next(r));
    EXPECT_EQ(reader.status(), DecodeStatus::ok) << reader.stop_reason();
    EXPECT_EQ(reader.offset(), s.bytes.size());
}

TEST(Recording, AVersion1FileHasNoMarkers) {
    // Version 1 gave bit 62 no meaning: a time with it set is a time (and the frame follows).
    Bytes bytes;
    append_recording_header(bytes, 0);
    bytes[4] = 1;
    Bytes frame;
    append_message(frame, Done{3, 1});
    append_recording_record(bytes, recording_marker_flag | 7, frame);
    RecordingReader reader(bytes);
    ASSERT_EQ(reader.status(), DecodeStatus::ok);
    EXPECT_EQ(reader.version(), 1);
    RecordedFrame r;
    ASSERT_TRUE(reader.next(r)) << reader.stop_reason();
    EXPECT_EQ(r.kind, RecordKind::frame);
    EXPECT_EQ(r.arrival_us, recording_marker_flag | 7);
    EXPECT_FALSE(reader.next(r));
    EXPECT_EQ(reader.status(), DecodeStatus::ok);
}

TEST(Recording, AMalformedCutStopsTheReaderAndSaysWhichRecordAndWhy) {
    Bytes cut;
    const Sample good = sample_with_cut(&cut);
    const std::size_t at = good.record_starts.back();
    const std::string record = "record 4 at byte " + std::to_string(at) + ": ";
    struct Case {
        std::size_t offset;  // into the marker
        std::vector<std::uint8_t> bytes;
        std::string why;
    };
    const std::vector<Case> cases = {
        {12, {0, 0, 0, 0, 0, 0, 0, 0}, "a cut record names no frame record (0)"},
        {12,
         {4, 0, 0, 0, 0, 0, 0, 0},
         "a cut record names frame record 4, but only 3 come before it"},
        {10, {7, 0}, "a cut record has 7 bytes, not 8"},
    };
    for (const Case& c : cases) {
        Bytes bytes = good.bytes;
        std::copy(c.bytes.begin(), c.bytes.end(), bytes.begin() + at + c.offset);
        if (c.why.find("7 bytes") != std::string::npos) bytes.resize(at + 12 + 7);
        RecordingReader reader(bytes);
        RecordedFrame r;
        for (int i = 0; i < 3; ++i) ASSERT_TRUE(reader.next(r));
        EXPECT_FALSE(reader.next(r));
        EXPECT_EQ(reader.status(), DecodeStatus::malformed) << c.why;
        EXPECT_EQ(reader.offset(), at);
        EXPECT_EQ(reader.stop_reason(), record + c.why + " (malformed)");
    }
    // A second cut no later than the first.
    Bytes bytes = good.bytes;
    bytes.insert(bytes.end(), cut.begin(), cut.end());
    RecordingReader reader(bytes);
    RecordedFrame r;
    for (int i = 0; i < 4; ++i) ASSERT_TRUE(reader.next(r));
    EXPECT_FALSE(reader.next(r));
    EXPECT_EQ(reader.stop_reason(), "record 5 at byte " + std::to_string(good.bytes.size()) +
                                        ": a cut record names frame record 2, not after the "
                                        "previous cut's 2 (malformed)");
    // Cut short: truncated, like a frame.
    const Bytes short_cut(good.bytes.begin(), good.bytes.end() - 3);
    RecordingReader truncated(short_cut);
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(truncated.next(r));
    EXPECT_FALSE(truncated.next(r));
    EXPECT_EQ(truncated.status(), DecodeStatus::need_more);
    EXPECT_EQ(truncated.offset(), at);
}

}  // namespace
}  // namespace fovea::proto
