#pragma once
// The transfer-function flags both volume front ends share (issue 12): --window W --level L,
// --window-preset NAME (3D Slicer's CT windows) or --tf-range LO,HI for the range, and
// --labels FILE|distinct for label volumes; tf_range_from_options (client/render) checks the
// range flags together.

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
    std::string window_preset;  ///< empty: none
    std::string labels;         ///< a label file, "distinct", or empty: not a label volume

    /// The range asked for (none: as default_range() says). Throws common::UsageError naming
    /// the flag for a bad value or flags that contradict each other (see
    /// tf_range_from_options).
    std::optional<TfRange> resolve() const {
        if (!window_preset.empty()) {
            if (window || level || !tf_range.empty()) {
                throw common::UsageError(
                    "--window-preset sets the window itself: give it "
                    "without --window/--level and --tf-range");
            }
            return window_preset_range(window_preset);
        }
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
    /// The transfer function to use: `tf` (a preset or ParaView file), or with --labels the
    /// label spec ("labels:FILE" / "labels:distinct", see TransferFunction::from_spec).
    /// Throws common::UsageError when --labels comes with a range flag: labels are drawn by
    /// value, no range applies.
    std::string tf_spec(const std::string& tf) const {
        if (labels.empty()) return tf;
        if (window || level || !tf_range.empty() || !window_preset.empty()) {
            throw common::UsageError(
                "--labels draws each value in its label's colour: "
                "--window/--level, --window-preset and --tf-range do not "
                "apply");
        }
        return std::string(labels_spec_prefix) + labels;
    }
};

/// What a label picture shows where the stream is still coarse (help, panel and README say
/// the same).
inline constexpr const char* labels_coarse_note =
    "a coarse super-voxel holds the mean of the labels beneath it, not a label, so it is drawn "
    "dark grey (not yet resolved) until its region arrives at full resolution; a value the "
    "table lacks is mid grey";

/// Adds the flags to `app`, bound to `args`. Call it after adding --tf, which --labels
/// excludes.
inline void add_tf_range_options(CLI::App& app, TfRangeArgs& args) {
    auto* window = app.add_option(
        "--window", args.window,
        "window width W: the transfer function spans [L - W/2, L + W/2] of the data values "
        "(with --level L; default: see --tf-range)");
    auto* level = app.add_option("--level", args.level, "window centre L (with --window)");
    auto* range = app.add_option(
        "--tf-range", args.tf_range,
        "LO,HI: the data values the transfer function spans; 'full': the data's whole range; "
        "'display': its 1st-99th percentiles, which the server computes (default: 'display' "
        "for a preset, so a float MRI is not drawn almost black; 'full' for a ParaView file, "
        "rescaled onto it as ParaView's 'rescale to data range' does, so it looks as in "
        "ParaView; 'full' also from an older server, which sends no percentiles)");
    auto* preset =
        app.add_option("--window-preset", args.window_preset,
                       "a CT window of 3D Slicer, in Hounsfield units: " + window_preset_list() +
                           " (instead of --window/--level or --tf-range)");
    preset->excludes(window)->excludes(level)->excludes(range);
    auto* labels = app.add_option(
        "--labels", args.labels,
        std::string("FILE|distinct: a label volume, each integer value drawn in its label's "
                    "colour, never blended: FILE a FreeSurfer colour table "
                    "(FreeSurferColorLUT.txt) or an ITK-SNAP label description, 'distinct' "
                    "well-separated colours per value; 0 is transparent. While streaming, ") +
            labels_coarse_note);
    labels->excludes(window)->excludes(level)->excludes(range)->excludes(preset);
    if (auto* tf = app.get_option_no_throw("--tf")) labels->excludes(tf);
}

}  // namespace fovea::client
