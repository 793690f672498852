#pragma once
// The transfer-function range flags both volume front ends share (issue 12): --window W
// --level L, or --tf-range LO,HI; tf_range_from_options (client/render) checks them together.

#include <CLI/CLI.hpp>
#include <optional>
#include <string>

#include "client/render/transfer_function.hpp"

namespace fovea::client {

/// The flags as given.
struct TfRangeArgs {
    std::optional<double> window, level;
    std::string tf_range;

    /// Throws common::UsageError naming the flag (see tf_range_from_options).
    std::optional<TfRange> resolve() const {
        return tf_range_from_options(window, level, tf_range);
    }
};

/// Adds the three flags to `app`, bound to `args`.
inline void add_tf_range_options(CLI::App& app, TfRangeArgs& args) {
    app.add_option("--window", args.window,
                   "window width W: the transfer function spans [L - W/2, L + W/2] of the data "
                   "values (with --level L; default: the data's whole range)");
    app.add_option("--level", args.level, "window centre L (with --window)");
    app.add_option("--tf-range", args.tf_range,
                   "LO,HI: the data values the transfer function spans (default: the data's "
                   "whole range; a ParaView file is rescaled onto it, as ParaView does)");
}

}  // namespace fovea::client
