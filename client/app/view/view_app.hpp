#pragma once
// fovea-view, the interactive front end (issue 6):
//
//   fovea-view --server HOST:PORT --dataset NAME [--fovea i,j,k | --fovea-mm x,y,z]
//              [--view +x] [--size N] [--layout 3d|four-up|axial|coronal|sagittal]
//              [--neurological] [--tf PRESET|FILE]
//              [--renderer thick|straightforward|leaves] [--bandwidth RATE] [--no-panel]
//              [--script FILE] [--tls [--ca FILE]] [--token-file FILE [--allow-plaintext-token]]
//
// A window shows the picture refining as nodes arrive. Three threads: the receiver owns the
// socket (as in fovea-client), the render thread owns the Player and renders whenever data
// arrived or a setting changed, and the main thread runs the window — it polls input and
// redraws the last finished picture at about 60 Hz, so a slow render or network never
// freezes it. The UI only asks for a view; the render thread takes the newest request when it
// is free, so a drag never waits for a render.
//
// Mouse: left-drag turns the view about the volume centre (0.5° a pixel; across: about the
// view's up axis, along: about its right axis), right-drag or Shift+left-drag pans (the
// picture follows the mouse), the wheel zooms (×1.1 a notch, 0.25..64), a click (moved less
// than 4 px) moves the fovea to the voxel picked along that pixel's ray. Keys 1–6 snap to
// left, right, anterior, posterior, superior, inferior (keeping zoom and pan), 0 returns to
// the --view (zoom 1, pan 0), C toggles the fovea crosshair. Over the picture: the
// orientation letters of the world axis nearest each edge (RAS: R L A P S I), a world-axis
// triad (x red, y green, z blue) and the crosshair.
//
// --layout four-up shows 3D Slicer's four panes (axial, 3-D, sagittal, coronal; L cycles 3d,
// four-up, axial, coronal, sagittal): a click or drag in a slice moves the fovea to the voxel
// under it, the wheel over a slice steps through it.
//
// --fovea-mm names the first fovea in world mm: the stream opens at the centre voxel and,
// once Opened gives the data set's affine, moves to the voxel that position falls in.
//
// A script (--script, script.hpp) plays timed input, one action a line: `wait MS`,
// `click X Y` (window pixels), `drag X0 Y0 X1 Y1 [MS] [shift]`, `wheel N`, `key NAME`,
// `screenshot FILE.png`, `quit`. Every action is logged to standard output with its time
// since start, every fovea change as `fovea i,j,k`, every view change as `view az=…,el=…,
// roll=… zoom=… pan=R,U direction=… up=… name=…` (%.17g: enough to rebuild the Camera),
// every pick as `pick pixel=X,Y size=N view …` (the view of the picture clicked), and the UI
// rate over each drag as `ui_fps_while_dragging F (…)`.

#include <iosfwd>

namespace fovea::client::view {

/// Runs fovea-view; returns the exit code (0 ok, 1 failure — no display, unreachable server,
/// unknown data set —, 2 usage error).
int run_view(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace fovea::client::view
