#pragma once
// Built-in phantoms, generated in code at any size (../shared/DATA.md): the 3-D Shepp–Logan
// head (ellipsoid table of Kak & Slaney, "Principles of Computerized Tomographic Imaging",
// Table 3.2) and the Marschner–Lobb test signal (f_M = 6, alpha = 0.25). They are the default
// data set when no data directory is given.

#include <optional>
#include <string>
#include <string_view>

#include "common/volume/volume.hpp"

namespace fovea::common {

enum class PhantomKind { shepp_logan, marschner_lobb };

/// A parsed `phantom:NAME:SIZE[:TYPE]` spec: NAME is `shepp-logan` or `marschner-lobb`, SIZE
/// is `N` (a cube) or `NxMxK`, each side in [1, 2048], TYPE `u8` (the default) or `u16`.
struct PhantomSpec {
    PhantomKind kind = PhantomKind::shepp_logan;
    Dims3 dims{0, 0, 0};
    ScalarType type = ScalarType::u8;
};

/// True when `spec` starts with "phantom:".
bool is_phantom_spec(std::string_view spec);
/// Parses a phantom spec; throws UsageError naming the spec and what is wrong.
PhantomSpec parse_phantom_spec(std::string_view spec);

/// Samples the phantom at voxel centres over [-1, 1] on each axis and stores it as spec.type,
/// round(top · v / max v) with top 255 (u8) or 65535 (u16); v < 0 clamps to 0. Spacing 1.
/// Uses all cores.
Volume make_phantom(const PhantomSpec& spec);

/// The continuous phantom density at a point of [-1, 1]^3 (before the u8 scaling).
double shepp_logan_density(double x, double y, double z);
double marschner_lobb_density(double x, double y, double z);

}  // namespace fovea::common
