#pragma once
// The --script language of fovea-view (issue 6), shared by the volume and the map view: timed
// input, one action a line; blank lines and lines starting with # are skipped.
//
//   wait MS                          do nothing for MS milliseconds
//   wait done [MS]                   until the stream is complete or stopped (the server's
//                                    Done), at most MS milliseconds (default 60000)
//   click X Y                        a left click at window pixel (X, Y)
//   drag X0 Y0 X1 Y1 [MS] [shift]    a left-drag (with Shift held: a pan in the volume view)
//                                    from (X0, Y0) to (X1, Y1) over MS milliseconds (default
//                                    300), one mouse move a UI frame; the next action waits
//                                    for its release
//   wheel N                          N wheel notches over the picture's centre (N > 0 zooms
//                                    in, N < 0 out; may be fractional)
//   key NAME                         a key press (window.hpp's parse_key names)
//   screenshot FILE.png              what the window shows, once the picture is up to date
//   quit                             end the session

#include <filesystem>
#include <string>
#include <vector>

#include "client/app/view/window.hpp"

namespace fovea::client::view::detail {

/// One scripted action.
struct Action {
    enum class Kind { wait, wait_done, click, drag, wheel, key, screenshot, quit } kind = Kind::wait;
    double a = 0, b = 0;  // wait, wait_done: a = MS; click: (a, b); wheel: a = notches
    double c = 0, d = 0;  // drag: from (a, b) to (c, d) ...
    double ms = 300;      // ... over ms milliseconds
    bool shift = false;   // ... with Shift held
    Key key = Key::escape;
    std::string text;  // the line as written, for the log; the file for screenshot
};

/// Reads a script file. Throws common::UsageError naming the file (and the line) when it cannot
/// be read or a line is not one of the actions.
std::vector<Action> read_script(const std::filesystem::path& path);

}  // namespace fovea::client::view::detail
