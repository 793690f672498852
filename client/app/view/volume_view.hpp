#pragma once
// The volume view of fovea-view (issue 6): three threads — the receiver owns the socket, the
// render thread owns the Player, the main thread runs the window, its input, the script and
// the panel (see view_app.hpp for the whole picture).

#include <iosfwd>
#include <optional>
#include <string>

#include "client/app/volume_options.hpp"
#include "client/app/access_options.hpp"
#include "client/app/picture_options.hpp"
#include "client/app/tf_range_options.hpp"

namespace fovea::client::view::detail {

/// The volume view's command-line options (parsed by run_view).
/// fovea-view's options: the stream and picture options fovea-client takes too, and the
/// window's own.
struct ViewArgs : VolumeArgs {
    std::string script;
    TfRangeArgs tf_range;  ///< --window/--level or --tf-range
    PictureArgs picture;   ///< --background, --emphasis, --post-filter (as fovea-client)
    std::string layout = "3d";  ///< 3d, four-up, axial, coronal, sagittal
    bool neurological = false;  ///< slices: the patient's right on the screen's right
    bool no_panel = false;
    AccessArgs access;  ///< --tls, --ca, --token-file, --allow-plaintext-token
};

/// Opens the window, connects, opens args.dataset and shows it refining until Esc, quit or the
/// window closes; returns 0, or 1 when there is no display. Throws common::UsageError on a bad
/// option or script, other exceptions when the server cannot be reached or refuses.
int stream_view(const ViewArgs& args, std::ostream& out, std::ostream& err);

}  // namespace fovea::client::view::detail
