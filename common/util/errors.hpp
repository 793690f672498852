#pragma once
// Error types shared by every module (STYLE.md "Errors, by layer").
//
// Loading files and configuration throws one exception type per family, with a message that
// names the file or field; decoding bytes returns a status instead (see proto/). FOVEA_CHECK
// guards cheap invariants and stays on in release builds: a broken invariant throws, so a
// server can end the one session that hit it and keep serving the others.

#include <stdexcept>
#include <string>

namespace fovea::common {

/// A file or data set that cannot be read as what it claims to be.
class FormatError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

/// A command-line argument or configuration value that is out of its domain.
class UsageError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

/// An internal invariant that did not hold: a bug, never the user's input.
class InvariantError : public std::logic_error {
  public:
    using std::logic_error::logic_error;
};

[[noreturn]] void fail_check(const char* expression, const char* file, int line);

}  // namespace fovea::common

#define FOVEA_CHECK(condition)                                                         \
    do {                                                                               \
        if (!(condition)) ::fovea::common::fail_check(#condition, __FILE__, __LINE__); \
    } while (false)
