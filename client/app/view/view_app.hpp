#pragma once
// fovea-view, the interactive front end (issue 6):
//
//   fovea-view --server HOST:PORT --dataset NAME [--fovea i,j,k] [--view +x] [--size N]
//              [--tf PRESET|FILE] [--renderer thick|straightforward|leaves]
//              [--bandwidth RATE] [--no-panel] [--script FILE]
//
// A window shows the picture refining as nodes arrive. Three threads: the receiver owns the
// socket (as in fovea-client), the render thread owns the Player and renders whenever data
// arrived or a setting changed, and the main thread runs the window — it polls input and
// redraws the last finished picture at about 60 Hz, so a slow render or network never
// freezes it. A click moves the fovea to the voxel picked along that pixel's ray.
//
// A script (--script) plays timed input, one action a line: `wait MS`, `click X Y` (window
// pixels), `key NAME`, `screenshot FILE.png`, `quit`. Every action is logged to standard
// output with its time since start, and every fovea change as `fovea i,j,k`.

#include <iosfwd>

namespace fovea::client::view {

/// Runs fovea-view; returns the exit code (0 ok, 1 failure — no display, unreachable server,
/// unknown data set —, 2 usage error).
int run_view(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace fovea::client::view
