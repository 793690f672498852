#pragma once
// The map mode of fovea-view (issue 6), `fovea-view map ...`: the fisheye map of the maps
// issue in the window. A click moves the map fovea to the place clicked (the thesis's
// navigation) and tells the server, +/− change the distortion d, and the picture follows the
// stream.

#include <iosfwd>

namespace fovea::client::view::detail {

/// Runs the map mode with its own command line (argv[0] is "map"); returns the exit code as
/// run_view does (0 ok, 1 failure, 2 usage error).
int run_map_view(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace fovea::client::view::detail
