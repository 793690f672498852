#pragma once
// The picture flags both volume front ends share, so what the window shows can be written
// headless with the same words: --background, --emphasis, --post-filter. One definition of
// each, one parser, and one meaning of "on" (the window's E key turns on default_emphasis()).

#include <CLI/CLI.hpp>
#include <array>
#include <string>

#include "client/render/view.hpp"
#include "common/foveal/fovea.hpp"
#include "common/util/errors.hpp"

namespace fovea::client {

/// The flags as given.
struct PictureArgs {
    std::string background = "0,0,0";
    std::string emphasis;  ///< empty: off
    bool post_filter = false;

    /// Applies them to `render`. Throws common::UsageError naming the flag for a bad value.
    void apply(RenderSettings& render) const {
        render.background = parse_background(background);
        if (!emphasis.empty()) render.emphasis = parse_emphasis(emphasis);
        render.post_filter = post_filter;
    }

    /// "r,g,b", each in [0, 1].
    static std::array<float, 3> parse_background(const std::string& text) {
        const common::Vec3 v = common::parse_vec3(text, "--background");
        for (double c : v)
            if (!(c >= 0 && c <= 1))
                throw common::UsageError("--background '" + text + "': components in [0, 1]");
        return {float(v[0]), float(v[1]), float(v[2])};
    }
};

/// --layout, as both volume front ends take it (`window`: fovea-view's, whose L key cycles).
inline void add_layout_option(CLI::App& app, std::string& layout, bool window) {
    app.add_option("--layout", layout,
                   std::string("3d (default), four-up (3D Slicer's: axial, 3-D, sagittal, "
                               "coronal), axial, coronal or sagittal") +
                       (window ? "; L cycles them. The panes share the --size square (512 with "
                                 "--size 0 until the first picture sets it)"
                               : ": each picture written is that layout's square canvas of "
                                 "--size pixels (default 512), as fovea-view shows it"));
}

/// What `--emphasis on` and the window's E key both turn on.
inline Emphasis default_emphasis() { return parse_emphasis("on"); }

inline void add_picture_options(CLI::App& app, PictureArgs& args) {
    app.add_option("--background", args.background, "background r,g,b in [0, 1] (default 0,0,0)");
    app.add_option("--emphasis", args.emphasis,
                   "fovea emphasis: gain=G,radius=MM,translucent[=F],cutaway[=MM] or on/off "
                   "(on: gain 4, radius 20 mm; the window's E key)");
    app.add_flag("--post-filter", args.post_filter,
                 "low-pass filter following super-voxel size (the window's F key)");
}

}  // namespace fovea::client
