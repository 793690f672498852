#pragma once
// The transfer-function range flags both volume front ends share (issue 12): --window W
// --level L, or --tf-range LO,HI; tf_range_from_options (client/render) checks them together.

#include <CLI/CLI.hpp>
#include <optional>
#include <string>

#include "client/app/player.hpp"
#include "client/render/transfer_function.hpp"
#include "common/util/errors.hpp"

namespace fovea::client {

/// The flags as given.
struct TfRangeArgs {
    std::optional<double> window, level;
    std::string tf_range;

    /// Throws common::UsageError naming the flag (see tf_range_from_options). None for
    /// `--tf-range full` or `display`: default_range() says which.
    std::optional<TfRange> resolve() const {
        const bool keyword = tf_range == "full" || tf_range == "display";
        if (keyword && window) {
            throw common::UsageError("--tf-range " + tf_range +
                                     " and --window/--level both set the range: give one");
        }
        return tf_range_from_options(window, level, keyword ? std::string() : tf_range);
    }
    /// What spans the transfer function when resolve() gives no range.
    TfDefaultRange default_range() const {
        if (tf_range == "full") return TfDefaultRange::full;
        if (tf_range == "display") return TfDefaultRange::display;
        return TfDefaultRange::automatic;
    }
};

/// Adds the three flags to `app`, bound to `args`.
inline void add_tf_range_options(CLI::App& app, TfRangeArgs& args) {
    app.add_option("--window", args.window,
                   "window width W: the transfer function spans [L - W/2, L + W/2] of the data "
                   "values (with --level L; default: see --tf-range)");
    app.add_option("--level", args.level, "window centre L (with --window)");
    app.add_option("--tf-range", args.tf_range,
                   "LO,HI: the data values the transfer function spans; 'full': the data's "
                   "whole range; 'display': its 1st-99th percentiles, which the server computes "
                   "(default: 'display' for a preset, so a float MRI is not drawn almost black; "
                   "'full' for a ParaView file, rescaled onto it as ParaView's 'rescale to data "
                   "range' does, so it looks as in ParaView; 'full' also from an older server, "
                   "which sends no percentiles)");
}

}  // namespace fovea::client
