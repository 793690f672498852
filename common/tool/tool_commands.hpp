#pragma once
// fovea-tool: inspect, transform and foveate one volume from the command line (issue 2).
//
//   fovea-tool info FILE [--levels L]
//   fovea-tool transform FILE [--levels L] [--threads N]
//   fovea-tool write FILE --out PATH
//   fovea-tool foveate FILE (--fovea i,j,k | --fovea-mm x,y,z) --rate R [--levels L]
//                           [--slice AXIS=K] --out PATH
//
// FILE is any path load_volume reads, or a `phantom:NAME:SIZE[:TYPE]` spec.

#include <ostream>

namespace fovea::tool {

/// Runs fovea-tool with the given arguments, writing results to `out` and one-line errors to
/// `err`. Returns the process exit code: 0 on success, 1 when the work failed (unreadable
/// file, lossy round trip), 2 for a usage error.
int run(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace fovea::tool
