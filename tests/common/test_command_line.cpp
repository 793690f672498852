// The command-line conventions the four programs share (common/util/command_line.hpp):
// durations with units, a bare number meaning seconds; and each program run with a bad option
// exits 2 with one line naming the program and the option, --help exits 0.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "common/util/command_line.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::test {
namespace {

using namespace std::chrono_literals;
using common::cli::parse_duration;

TEST(CommandLine, DurationsTakeUnitsAndABareNumberIsSeconds) {
    EXPECT_EQ(parse_duration("120", "--x"), 120s);
    EXPECT_EQ(parse_duration("120s", "--x"), 120s);
    EXPECT_EQ(parse_duration("0.5", "--x"), 500ms);
    EXPECT_EQ(parse_duration("250ms", "--x"), 250ms);
    EXPECT_EQ(parse_duration("2min", "--x"), 120s);
    EXPECT_EQ(parse_duration("1.5h", "--x"), 5400s);
    EXPECT_EQ(parse_duration("0", "--x"), 0ms);
    for (const char* bad :
         {"", "s", "ms", "-1s", "5parsecs", "10 s", "nan", "inf", "1e300h", "2 min", "min"}) {
        try {
            parse_duration(bad, "--idle-timeout");
            ADD_FAILURE() << "accepted '" << bad << "'";
        } catch (const common::UsageError& e) {
            EXPECT_NE(std::string(e.what()).find("--idle-timeout '" + std::string(bad) + "'"),
                      std::string::npos)
                << e.what();
        }
    }
    EXPECT_THROW(common::cli::parse_duration_in("10ms", "--x", 50ms, 24h), common::UsageError);
    EXPECT_EQ(common::cli::parse_duration_in("50ms", "--x", 50ms, 24h), 50ms);
}

struct ProgramRun {
    int code = -1;
    std::string out, err;
};

ProgramRun run(const std::string& command) {
    TempDir tmp;
    const std::string cmd = "timeout 60 " + command + " >" + (tmp / "out").string() + " 2>" +
                            (tmp / "err").string() + " </dev/null";
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(tmp / "out"), slurp(tmp / "err")};
}

// Each program with a command line that is whole but for the bad option, so that is the error.
struct Program {
    const char* name;
    std::string path;
    std::string whole;
};

std::vector<Program> programs() {
    const std::string access = " --server 127.0.0.1:1 --dataset ch2";
    std::vector<Program> p{{"fovea-server", FOVEA_SERVER_PATH, " --port 0"},
                           {"fovea-client", FOVEA_CLIENT_PATH, access + " --fovea 1,1,1"},
                           {"fovea-tool", FOVEA_TOOL_PATH, " info phantom:shepp-logan:16"}};
#ifdef FOVEA_VIEW_PATH
    p.push_back({"fovea-view", FOVEA_VIEW_PATH, access});
#endif
    return p;
}

TEST(CommandLine, EveryProgramExitsTwoOnABadOptionNamingIt) {
    for (const Program& p : programs()) {
        const ProgramRun r = run(p.path + p.whole + " --no-such-option");
        EXPECT_EQ(r.code, common::cli::exit_usage) << p.name << "\n" << r.err;
        EXPECT_EQ(r.err.rfind(std::string(p.name) + ": ", 0), 0u) << p.name << "\n" << r.err;
        EXPECT_NE(r.err.find("--no-such-option"), std::string::npos) << p.name << "\n" << r.err;
        EXPECT_NE(r.err.find(std::string(p.name) + " --help"), std::string::npos) << r.err;
        EXPECT_TRUE(r.out.empty()) << p.name;
        const ProgramRun help = run(p.path + " --help");
        EXPECT_EQ(help.code, common::cli::exit_ok) << p.name << "\n" << help.err;
        EXPECT_NE(help.out.find("--help"), std::string::npos) << p.name;
    }
}

TEST(CommandLine, AValueOutOfItsRangeIsAUsageError) {
    // CLI11's own checks (fovea-server exited 105 here) and ours give 2 alike.
    ProgramRun r = run(std::string(FOVEA_SERVER_PATH) + " --threads 0");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("--threads"), std::string::npos) << r.err;
    r = run(std::string(FOVEA_SERVER_PATH) + " --idle-timeout 5parsecs --port 0");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("--idle-timeout '5parsecs'"), std::string::npos) << r.err;
    r = run(std::string(FOVEA_CLIENT_PATH) +
            " --server 127.0.0.1:1 --dataset x --fovea 1,1,1 --every 5parsecs");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("--every '5parsecs'"), std::string::npos) << r.err;
}

// The two map commands share their flags: a distortion out of range is refused by both alike,
// before anything connects.
TEST(CommandLine, BothMapCommandsCheckTheirFlagsTheSameWay) {
    std::vector<std::string> maps{std::string(FOVEA_CLIENT_PATH) + " map"};
#ifdef FOVEA_VIEW_PATH
    maps.push_back(std::string(FOVEA_VIEW_PATH) + " map");
#endif
    for (const std::string& map : maps) {
        for (const char* bad : {" --d 500", " --gamma 0.9", " --extent-km 0"}) {
            const ProgramRun r =
                run(map + " --server 127.0.0.1:1 --dataset states-10m --fovea -72,41" + bad);
            EXPECT_EQ(r.code, 2) << map << bad << "\n" << r.err;
            EXPECT_NE(r.err.find(std::string(bad).substr(1, std::string(bad).find(' ', 1) - 1)),
                      std::string::npos)
                << map << bad << "\n"
                << r.err;
        }
    }
}

// The README's options table is what the programs' --help says today: made again from this
// build, it is the committed table byte for byte (rerun scripts/command-lines.sh after changing
// an option).
TEST(CommandLine, TheOptionsTableIsTheProgramsOwnHelp) {
    const std::filesystem::path source = std::filesystem::path(FOVEA_TEST_DATA_DIR) / ".." / "..";
    const std::filesystem::path build =
        std::filesystem::path(FOVEA_SERVER_PATH).parent_path().parent_path();
    TempDir tmp;
    const ProgramRun r =
        run("env FOVEA_COMMAND_LINES_OUT=" + (tmp / "table.md").string() + " bash " +
            (source / "scripts" / "command-lines.sh").string() + " " + build.string());
    ASSERT_EQ(r.code, 0) << r.err;
    const std::string readme = slurp(source / "README.md");
    const std::string begin = "<!-- options:begin -->\n", end = "<!-- options:end -->\n";
    const std::size_t from = readme.find(begin), to = readme.find(end);
    ASSERT_NE(from, std::string::npos);
    ASSERT_NE(to, std::string::npos);
    EXPECT_EQ(slurp(tmp / "table.md"), readme.substr(from + begin.size(), to - from - begin.size()))
        << "the README's options table is stale: run scripts/command-lines.sh";
}

}  // namespace
}  // namespace fovea::test
