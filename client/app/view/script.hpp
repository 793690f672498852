#pragma once
// The --script language of fovea-view (issue 6), shared by the volume and the map view: timed
// input, one action a line — `wait MS`, `click X Y` (window pixels), `key NAME`,
// `screenshot FILE.png`, `quit`; blank lines and lines starting with # are skipped.

#include <filesystem>
#include <string>
#include <vector>

#include "client/app/view/window.hpp"

namespace fovea::client::view::detail {

/// One scripted action.
struct Action {
    enum class Kind { wait, click, key, screenshot, quit } kind = Kind::wait;
    double a = 0, b = 0;
    Key key = Key::escape;
    std::string text;  // the line as written, for the log; the file for screenshot
};

/// Reads a script file. Throws common::UsageError naming the file (and the line) when it cannot
/// be read or a line is not one of the actions.
std::vector<Action> read_script(const std::filesystem::path& path);

}  // namespace fovea::client::view::detail
