#pragma once
// The command-line conventions the four programs share, so each thing is said one way:
//
//   exit codes   0 ok, 1 failure (a file, a server, a stream), 2 usage (a bad option or value)
//   errors       one line on stderr, "PROGRAM: what is wrong", naming the option or file
//   durations    a number with a unit, "250ms", "30s", "2min", "1h"; a bare number is seconds
//   help         --help prints the options on stdout and exits 0
//
// Header-only over CLI11 (itself header-only), so common/ gains no link dependency.

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>

#include "common/util/errors.hpp"

namespace fovea::common::cli {

inline constexpr int exit_ok = 0;
inline constexpr int exit_failure = 1;
inline constexpr int exit_usage = 2;

/// Parses the command line. nullopt: go on. Otherwise the exit code to return at once: 0 after
/// --help (printed to `out`), 2 after a bad command line ("PROGRAM: the error" and a pointer to
/// --help on `err`), whatever code CLI11 would have used.
inline std::optional<int> parse(CLI::App& app, std::string_view program, int argc,
                                const char* const* argv, std::ostream& out, std::ostream& err) {
    try {
        app.parse(argc, argv);
        return std::nullopt;
    } catch (const CLI::CallForHelp& e) {
        app.exit(e, out, err);
        return exit_ok;
    } catch (const CLI::CallForAllHelp& e) {
        app.exit(e, out, err);
        return exit_ok;
    } catch (const CLI::CallForVersion& e) {
        app.exit(e, out, err);
        return exit_ok;
    } catch (const CLI::ParseError& e) {
        err << program << ": " << e.what() << "\n"
            << "Run " << program << " --help for the options.\n";
        return exit_usage;
    }
}

/// A duration: a finite number ≥ 0 followed by ms, s, min or h, or by nothing (seconds).
/// Throws UsageError naming `option` and the text otherwise.
inline std::chrono::milliseconds parse_duration(std::string_view text, std::string_view option) {
    const std::string s(text);
    std::size_t used = 0;
    double v = -1;
    try {
        v = std::stod(s, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    const std::string unit = s.substr(std::min(used, s.size()));
    double scale = 0;
    if (unit.empty() || unit == "s") {
        scale = 1000;
    } else if (unit == "ms") {
        scale = 1;
    } else if (unit == "min") {
        scale = 60'000;
    } else if (unit == "h") {
        scale = 3'600'000;
    }
    const double ms = v * scale;
    if (used == 0 || !(scale > 0) || !(v >= 0) || !std::isfinite(ms) || ms > 1e15) {
        throw UsageError(std::string(option) + " '" + s +
                         "': expected a duration like 250ms, 30s or 2min (a bare number is "
                         "seconds)");
    }
    return std::chrono::milliseconds(std::llround(ms));
}

/// parse_duration, and then at least `lo` and at most `hi`; throws UsageError naming `option`.
inline std::chrono::milliseconds parse_duration_in(std::string_view text, std::string_view option,
                                                   std::chrono::milliseconds lo,
                                                   std::chrono::milliseconds hi) {
    const auto d = parse_duration(text, option);
    if (d < lo || d > hi) {
        throw UsageError(std::string(option) + " '" + std::string(text) + "': must be " +
                         std::to_string(lo.count()) + "ms to " + std::to_string(hi.count()) + "ms");
    }
    return d;
}

/// Runs the program's body with the shared error rule: UsageError → "PROGRAM: what", exit 2;
/// any other exception → "PROGRAM: what", exit 1; else the body's own code.
template <class Body>
int run(std::string_view program, std::ostream& err, Body&& body) {
    try {
        return body();
    } catch (const UsageError& e) {
        err << program << ": " << e.what() << "\n";
        return exit_usage;
    } catch (const std::exception& e) {
        err << program << ": " << e.what() << "\n";
        return exit_failure;
    }
}

}  // namespace fovea::common::cli
