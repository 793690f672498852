#pragma once
// fovea-client, the headless front end (issue 4):
//
//   fovea-client --server HOST:PORT --dataset NAME --fovea i,j,k [--view +x] [--size N]
//                [--tf PRESET|FILE] [--renderer thick|straightforward|leaves]
//                [--emphasis ...] [--post-filter] [--every 100ms] [--until done|rate=R|bytes=B]
//                [--out DIR] [--format png|exr] [--record FILE.fvs] [--save-volume FILE]
//                [--bandwidth RATE] [--quantize STEP]
//   fovea-client replay FILE.fvs [render options]
//   fovea-client list --server HOST:PORT
//
// Every command that connects (streaming, list, map) also takes [--tls [--ca FILE]]
// [--token-file FILE [--allow-plaintext-token]] (PROTOCOL.md §1.5).
//
// Standard input may move the fovea mid-run: a line `fovea i,j,k`.

#include <iosfwd>

namespace fovea::client {

/// Runs fovea-client; returns the exit code (0 ok, 1 failure after writing what was received,
/// 2 usage error).
int run_headless(int argc, const char* const* argv, std::istream& in, std::ostream& out,
                 std::ostream& err);

}  // namespace fovea::client
