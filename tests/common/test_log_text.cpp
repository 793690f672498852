// Peer text made safe for the log, and token files read alike on every system (issue 10).

#include <gtest/gtest.h>

#include <fstream>

#include "common/util/errors.hpp"
#include "common/util/log_text.hpp"
#include "common/util/token_file.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::test {
namespace {

using common::printable_for_log;

TEST(PrintableForLog, KeepsPlainTextAsItIs) {
    EXPECT_EQ(printable_for_log("fovea-client 0.1"), "fovea-client 0.1");
    EXPECT_EQ(printable_for_log("Zürich ✓"), "Zürich ✓");
    EXPECT_EQ(printable_for_log(""), "");
}

TEST(PrintableForLog, EscapesControlCharactersSoNoLineCanBeForged) {
    EXPECT_EQ(printable_for_log("a\nsession 9: forged"), "a\\nsession 9: forged");
    EXPECT_EQ(printable_for_log("x\r\ty"), "x\\r\\ty");
    EXPECT_EQ(printable_for_log("\x1b[31mred\x1b[0m"), "\\x1B[31mred\\x1B[0m");
    EXPECT_EQ(printable_for_log(std::string("nul\0end", 7)), "nul\\x00end");
    EXPECT_EQ(printable_for_log("del\x7f"), "del\\x7F");
}

TEST(PrintableForLog, EscapesTheBackslashSoEscapesAreUnambiguous) {
    EXPECT_EQ(printable_for_log("a\\nb"), "a\\\\nb");
}

TEST(PrintableForLog, EscapesBytesThatAreNotUtf8AndInvisibleCodePoints) {
    EXPECT_EQ(printable_for_log("ab\xc0\xaf"), "ab\\xC0\\xAF");       // overlong '/'
    EXPECT_EQ(printable_for_log("\xed\xa0\x80"), "\\xED\\xA0\\x80");  // a surrogate
    EXPECT_EQ(printable_for_log("cut\xe2\x9c"), "cut\\xE2\\x9C");     // cut short
    EXPECT_EQ(printable_for_log("\xc2\x9b"
                                "2J"),
              "\\u{009B}2J");  // C1 CSI
    EXPECT_EQ(printable_for_log("abc\xe2\x80\xae"
                                "gpj"),
              "abc\\u{202E}gpj");  // bidi override
    EXPECT_EQ(printable_for_log("\xef\xbb\xbfx"), "\\u{FEFF}x");
}

TEST(PrintableForLog, CapsTheLengthAndSaysHowLongTheTextWas) {
    const std::string long_name(5000, 'a');
    const std::string out = printable_for_log(long_name, 20);
    EXPECT_EQ(out, std::string(20, 'a') + "…(5000 bytes)");
    // An escape is never cut in half.
    EXPECT_EQ(printable_for_log("abcdefghi\n", 10), "abcdefghi…(10 bytes)");
    // The default cap holds the longest string the protocol allows.
    EXPECT_LE(printable_for_log(std::string(4096, '\n')).size(), common::log_text_max_bytes + 20);
}

std::string token_from(const TempDir& dir, const std::string& content) {
    const auto path = dir / "token";
    std::ofstream(path, std::ios::binary) << content;
    return common::read_token_file(path.string());
}

TEST(ReadTokenFile, DropsTheLineEndOfAnySystem) {
    TempDir dir;
    EXPECT_EQ(token_from(dir, "s3cret"), "s3cret");
    EXPECT_EQ(token_from(dir, "s3cret\n"), "s3cret");
    EXPECT_EQ(token_from(dir, "s3cret\r\n"), "s3cret");
    EXPECT_EQ(token_from(dir, "s3cret\r"), "s3cret");
    EXPECT_EQ(token_from(dir, "s3cret\nsecond line\n"), "s3cret");
    EXPECT_EQ(token_from(dir, "with spaces \n"), "with spaces ");
}

TEST(ReadTokenFile, RefusesAnEmptyOrUnreadableFileNamingIt) {
    TempDir dir;
    for (const char* empty : {"", "\n", "\r\n"}) {
        try {
            token_from(dir, empty);
            ADD_FAILURE() << "an empty token was accepted";
        } catch (const common::UsageError& e) {
            EXPECT_NE(std::string(e.what()).find((dir / "token").string()), std::string::npos)
                << e.what();
            EXPECT_NE(std::string(e.what()).find("no token"), std::string::npos) << e.what();
        }
    }
    const std::string missing = (dir / "missing").string();
    try {
        common::read_token_file(missing, "--token-file");
        ADD_FAILURE() << "a missing file was accepted";
    } catch (const common::UsageError& e) {
        EXPECT_EQ(std::string(e.what()), "--token-file " + missing + ": cannot read the file");
    }
    EXPECT_THROW(token_from(dir, std::string(4097, 't')), common::UsageError);
}

}  // namespace
}  // namespace fovea::test
