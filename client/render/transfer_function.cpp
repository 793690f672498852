#include "client/render/transfer_function.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <utility>

#include "common/util/errors.hpp"

namespace fovea::client {
namespace {

using common::FormatError;
using common::UsageError;

/// α is clamped below 1 before σ = −ln(1 − α) / u, so a fully opaque point gives a large but
/// finite extinction (about 13.8 per opacity unit) that composites without infinities.
constexpr double max_alpha = 1 - 1e-6;
/// The largest baked table: one entry per value of 20-bit data, 16 MiB of samples.
constexpr std::size_t max_table_entries = std::size_t{1} << 20;

// ---------------------------------------------------------------------------------------------
// Presets, defined over the normalised range t ∈ [0, 1] and stretched to [value_min, value_max].
// Opacities are per opacity unit (by default one voxel), kept small for soft structures so that
// a volume a few hundred voxels deep stays translucent rather than showing its outer surface.

struct PresetColor {
    double t, r, g, b;
};
struct PresetOpacity {
    double t, alpha, midpoint = 0.5, sharpness = 0;
};
struct Preset {
    std::string_view name;
    std::vector<PresetColor> colors;
    std::vector<PresetOpacity> opacities;
};

const std::vector<Preset>& presets() {
    static const std::vector<Preset> table = {
        // grayscale: black → white; α rises linearly from 0 to 0.05, so brightness and density
        // both follow the value and a whole MRI head reads as a translucent gray volume.
        {"grayscale", {{0, 0, 0, 0}, {1, 1, 1, 1}}, {{0, 0}, {1, 0.05}}},
        // mri-brain (T1): everything below 10 % (air, noise) fully transparent; CSF and soft
        // tissue warm brown-orange and faint (α ≤ 0.03); bright tissue (white matter, fat)
        // light peach to white and denser (α 0.07 at 80 %, 0.1 at the top).
        {"mri-brain",
         {{0, 0, 0, 0},
          {0.1, 0.25, 0.1, 0.05},
          {0.3, 0.8, 0.45, 0.3},
          {0.55, 0.95, 0.78, 0.62},
          {0.8, 1, 0.95, 0.88},
          {1, 1, 1, 1}},
         {{0, 0}, {0.1, 0}, {0.3, 0.01}, {0.55, 0.03}, {0.8, 0.07}, {1, 0.1}}},
        // ct-bone: transparent below 60 % of the range (air, soft tissue); above, bone in ivory
        // to white, α rising steeply to 0.3 at 70 % and 0.8 at the top, so bone is opaque.
        {"ct-bone",
         {{0, 0, 0, 0}, {0.6, 0.8, 0.55, 0.4}, {0.75, 0.95, 0.88, 0.75}, {1, 1, 1, 0.96}},
         {{0, 0}, {0.6, 0}, {0.7, 0.3}, {1, 0.8}}},
        // ct-soft-tissue: transparent below 28 %; soft tissue reddish and translucent between 30
        // and 50 % (α 0.03 to 0.05); denser values light up towards bone, pale ivory and more
        // opaque (α 0.3 at 75 %, 0.5 at the top).
        {"ct-soft-tissue",
         {{0, 0, 0, 0},
          {0.25, 0.55, 0.15, 0.1},
          {0.4, 0.85, 0.35, 0.25},
          {0.5, 0.95, 0.6, 0.45},
          {0.7, 0.95, 0.9, 0.8},
          {1, 1, 1, 1}},
         {{0, 0}, {0.28, 0}, {0.35, 0.03}, {0.5, 0.05}, {0.6, 0.1}, {0.75, 0.3}, {1, 0.5}}},
        // hot: black → red (40 %) → yellow (80 %) → white, α linear from 0 to 0.05 as in
        // grayscale; a false-colour view of any scalar field.
        {"hot", {{0, 0, 0, 0}, {0.4, 1, 0, 0}, {0.8, 1, 1, 0}, {1, 1, 1, 1}}, {{0, 0}, {1, 0.05}}},
    };
    return table;
}

std::string preset_list() {
    std::string list;
    for (const auto& p : presets()) {
        if (!list.empty()) list += ", ";
        list += p.name;
    }
    return list;
}

// ---------------------------------------------------------------------------------------------
// Evaluation.

/// The first point whose x is ≥ value (points sorted by x). As vtkPiecewiseFunction, a value
/// exactly on a point takes the segment that ends there, so with duplicate x values (a step)
/// the value at the step is the left one.
template <class Point>
std::size_t first_not_before(const std::vector<Point>& points, double value) {
    const auto it = std::lower_bound(points.begin(), points.end(), value,
                                     [](const Point& p, double v) { return p.x < v; });
    return static_cast<std::size_t>(std::distance(points.begin(), it));
}

/// vtkPiecewiseFunction's curve between two points at the normalised position s ∈ (0, 1]:
/// s is first remapped so that the midpoint lands at 0.5; sharpness < 0.01 is linear, > 0.99
/// a step at the midpoint, and in between a Hermite curve whose position is compressed
/// towards the ends by the power 1 + 10·sharpness and whose end tangents are
/// (1 − sharpness)·(y1 − y0), clamped into [min(y0, y1), max(y0, y1)].
double piecewise_segment(double s, double y0, double y1, double midpoint, double sharpness) {
    // Midpoints of exactly 0 or 1 would divide by zero; VTK moves them inside the same way.
    midpoint = std::clamp(midpoint, 1e-5, 1 - 1e-5);
    s = s < midpoint ? 0.5 * s / midpoint : 0.5 + 0.5 * (s - midpoint) / (1 - midpoint);

    if (sharpness > 0.99) return s < 0.5 ? y0 : y1;
    if (sharpness < 0.01) return (1 - s) * y0 + s * y1;

    if (s < 0.5) {
        s = 0.5 * std::pow(s * 2, 1 + 10 * sharpness);
    } else if (s > 0.5) {
        s = 1 - 0.5 * std::pow((1 - s) * 2, 1 + 10 * sharpness);
    }
    const double ss = s * s;
    const double sss = ss * s;
    const double h1 = 2 * sss - 3 * ss + 1;
    const double h2 = -2 * sss + 3 * ss;
    const double h3 = sss - 2 * ss + s;
    const double h4 = sss - ss;
    const double tangent = (1 - sharpness) * (y1 - y0);
    const double y = h1 * y0 + h2 * y1 + h3 * tangent + h4 * tangent;
    return std::clamp(y, std::min(y0, y1), std::max(y0, y1));
}

float to_sigma(double alpha, double opacity_unit) {
    const double a = std::clamp(alpha, 0.0, max_alpha);
    return static_cast<float>(-std::log1p(-a) / opacity_unit);
}

// ---------------------------------------------------------------------------------------------
// Colour spaces, as vtkMath and vtkColorTransferFunction compute them (VTK's own constants and
// branch thresholds, so that a ParaView preset gives ParaView's colours between its points).

using Rgb = std::array<double, 3>;
constexpr double pi = 3.14159265358979323846;

Rgb rgb_to_hsv(const Rgb& c) {
    // vtkMath::RGBToHSV: hue in [0, 1), hue 0 for greys.
    const double r = c[0], g = c[1], b = c[2];
    double cmax = r, cmin = r;
    if (g > cmax) {
        cmax = g;
    } else if (g < cmin) {
        cmin = g;
    }
    if (b > cmax) {
        cmax = b;
    } else if (b < cmin) {
        cmin = b;
    }
    const double v = cmax;
    const double s = v > 0 ? (cmax - cmin) / cmax : 0;
    double h = 0;
    if (s > 0) {
        if (r == cmax) {
            h = (1.0 / 6.0) * (g - b) / (cmax - cmin);
        } else if (g == cmax) {
            h = 1.0 / 3.0 + (1.0 / 6.0) * (b - r) / (cmax - cmin);
        } else {
            h = 2.0 / 3.0 + (1.0 / 6.0) * (r - g) / (cmax - cmin);
        }
        if (h < 0) h += 1;
    }
    return {h, s, v};
}

Rgb hsv_to_rgb(const Rgb& c) {
    const double h = c[0], s = c[1], v = c[2];
    constexpr double third = 1.0 / 3.0, sixth = 1.0 / 6.0, two_thirds = 2.0 / 3.0,
                     five_sixths = 5.0 / 6.0;
    double r, g, b;
    if (h > sixth && h <= third) {
        g = 1, r = (third - h) / sixth, b = 0;
    } else if (h > third && h <= 0.5) {
        g = 1, b = (h - third) / sixth, r = 0;
    } else if (h > 0.5 && h <= two_thirds) {
        b = 1, g = (two_thirds - h) / sixth, r = 0;
    } else if (h > two_thirds && h <= five_sixths) {
        b = 1, r = (h - two_thirds) / sixth, g = 0;
    } else if (h > five_sixths && h <= 1) {
        r = 1, b = (1 - h) / sixth, g = 0;
    } else {
        r = 1, g = h / sixth, b = 0;
    }
    return {(s * r + (1 - s)) * v, (s * g + (1 - s)) * v, (s * b + (1 - s)) * v};
}

// VTK's reference white (observer 2°, illuminant D65) and sRGB matrices, rounded as VTK has them.
constexpr double white_x = 0.9505, white_y = 1.000, white_z = 1.089;

Rgb rgb_to_lab(const Rgb& c) {
    auto linear = [](double v) {
        return v > 0.04045 ? std::pow((v + 0.055) / 1.055, 2.4) : v / 12.92;
    };
    const double r = linear(c[0]), g = linear(c[1]), b = linear(c[2]);
    const double x = r * 0.4124 + g * 0.3576 + b * 0.1805;
    const double y = r * 0.2126 + g * 0.7152 + b * 0.0722;
    const double z = r * 0.0193 + g * 0.1192 + b * 0.9505;
    auto f = [](double t) {
        return t > 0.008856 ? std::pow(t, 1.0 / 3.0) : 7.787 * t + 16.0 / 116.0;
    };
    const double fx = f(x / white_x), fy = f(y / white_y), fz = f(z / white_z);
    return {116 * fy - 16, 500 * (fx - fy), 200 * (fy - fz)};
}

Rgb lab_to_rgb(const Rgb& lab) {
    const double fy = (lab[0] + 16) / 116;
    const double fx = lab[1] / 500 + fy;
    const double fz = fy - lab[2] / 200;
    auto finv = [](double t) {
        const double cube = std::pow(t, 3);
        return cube > 0.008856 ? cube : (t - 16.0 / 116.0) / 7.787;
    };
    const double x = white_x * finv(fx), y = white_y * finv(fy), z = white_z * finv(fz);
    Rgb c = {x * 3.2406 + y * -1.5372 + z * -0.4986, x * -0.9689 + y * 1.8758 + z * 0.0415,
             x * 0.0557 + y * -0.2040 + z * 1.0570};
    for (double& v : c) v = v > 0.0031308 ? 1.055 * std::pow(v, 1 / 2.4) - 0.055 : 12.92 * v;
    // Out of gamut: VTK scales the brightest channel down to 1 (keeping the hue) and clips
    // negatives.
    const double top = std::max({c[0], c[1], c[2]});
    if (top > 1) {
        for (double& v : c) v /= top;
    }
    for (double& v : c) v = std::max(v, 0.0);
    return c;
}

// Moreland's Msh: CIELAB in polar form (magnitude, saturation angle, hue angle).
Rgb lab_to_msh(const Rgb& lab) {
    const double m = std::sqrt(lab[0] * lab[0] + lab[1] * lab[1] + lab[2] * lab[2]);
    const double s = m > 0.001 ? std::acos(lab[0] / m) : 0;
    const double h = s > 0.001 ? std::atan2(lab[2], lab[1]) : 0;
    return {m, s, h};
}

Rgb msh_to_lab(const Rgb& msh) {
    return {msh[0] * std::cos(msh[1]), msh[0] * std::sin(msh[1]) * std::cos(msh[2]),
            msh[0] * std::sin(msh[1]) * std::sin(msh[2])};
}

/// a1 − a2 folded into [−π, π] (vtkColorTransferFunctionSignedAngleDiff).
double signed_angle_diff(double a1, double a2) {
    double d = a1 - a2;
    if (d >= 0) {
        while (d >= 2 * pi) d -= 2 * pi;
        if (d > pi) d = 2 * pi - d;
    } else {
        while (d <= -2 * pi) d += 2 * pi;
        if (d < -pi) d = d + 2 * pi;
    }
    return d;
}

/// A hue for an unsaturated end that keeps the perceived change between it and the saturated
/// end `msh` nearly constant (Moreland 2009, as vtkColorTransferFunctionAdjustHue).
double adjust_hue(const Rgb& msh, double unsaturated_m) {
    if (msh[0] >= unsaturated_m - 0.1) return msh[2];
    const double spin = msh[1] * std::sqrt(unsaturated_m * unsaturated_m - msh[0] * msh[0]) /
                        (msh[0] * std::sin(msh[1]));
    // Spin away from 0 except in the purple hues.
    return msh[2] > -0.3 * pi ? msh[2] + spin : msh[2] - spin;
}

Rgb diverging(double s, const Rgb& rgb1, const Rgb& rgb2) {
    Rgb msh1 = lab_to_msh(rgb_to_lab(rgb1));
    Rgb msh2 = lab_to_msh(rgb_to_lab(rgb2));
    // Two distinct saturated ends: white (at least M 88) in the middle, each half its own blend.
    if (msh1[1] > 0.05 && msh2[1] > 0.05 &&
        std::abs(signed_angle_diff(msh1[2], msh2[2])) > 0.33 * pi) {
        const double mid = std::max({msh1[0], msh2[0], 88.0});
        if (s < 0.5) {
            msh2 = {mid, 0, 0};
            s = 2 * s;
        } else {
            msh1 = {mid, 0, 0};
            s = 2 * s - 1;
        }
    }
    // An unsaturated end has no meaningful hue: give it one that suits the saturated end.
    if (msh1[1] < 0.05 && msh2[1] > 0.05) {
        msh1[2] = adjust_hue(msh2, msh1[0]);
    } else if (msh2[1] < 0.05 && msh1[1] > 0.05) {
        msh2[2] = adjust_hue(msh1, msh2[0]);
    }
    const Rgb msh = {(1 - s) * msh1[0] + s * msh2[0], (1 - s) * msh1[1] + s * msh2[1],
                     msh1[2] + s * signed_angle_diff(msh2[2], msh1[2])};
    return lab_to_rgb(msh_to_lab(msh));
}

Rgb lerp(const Rgb& a, const Rgb& b, double s) {
    return {(1 - s) * a[0] + s * b[0], (1 - s) * a[1] + s * b[1], (1 - s) * a[2] + s * b[2]};
}

// ---------------------------------------------------------------------------------------------
// ParaView preset files.

[[noreturn]] void bad_file(const std::filesystem::path& path, std::string_view key,
                           const std::string& what) {
    std::string message = path.string() + ": ";
    if (!key.empty()) message += "\"" + std::string(key) + "\" ";
    throw FormatError(message + what);
}

std::string number_text(double v) {
    std::ostringstream os;
    os << v;
    return os.str();
}

/// A flat array of finite numbers whose length is a multiple of 4, with at least one group.
std::vector<double> read_quads(const std::filesystem::path& path, const nlohmann::json& preset,
                               std::string_view key, std::string_view layout) {
    const auto& array = preset.at(std::string(key));
    if (!array.is_array())
        bad_file(path, key, "must be an array of numbers " + std::string(layout));
    std::vector<double> values;
    values.reserve(array.size());
    for (std::size_t i = 0; i < array.size(); ++i) {
        if (!array[i].is_number()) {
            bad_file(path, key, "element " + std::to_string(i) + " is not a number");
        }
        const double v = array[i].get<double>();
        if (!std::isfinite(v)) {
            bad_file(path, key, "element " + std::to_string(i) + " is not a finite number");
        }
        values.push_back(v);
    }
    if (values.empty()) bad_file(path, key, "has no points");
    if (values.size() % 4 != 0) {
        bad_file(path, key,
                 "has " + std::to_string(values.size()) + " numbers, not a multiple of 4 " +
                     std::string(layout));
    }
    for (std::size_t i = 4; i < values.size(); i += 4) {
        if (values[i] < values[i - 4]) {
            bad_file(path, key,
                     "point " + std::to_string(i / 4) + ": x = " + number_text(values[i]) +
                         " is less than the previous x = " + number_text(values[i - 4]) +
                         " (x must be non-decreasing)");
        }
    }
    return values;
}

void check_unit_range(const std::filesystem::path& path, std::string_view key, std::size_t point,
                      std::string_view what, double v) {
    if (!(v >= 0 && v <= 1)) {
        bad_file(path, key,
                 "point " + std::to_string(point) + ": " + std::string(what) + " = " +
                     number_text(v) + " is outside [0, 1]");
    }
}

/// The preset object of a file: the object itself, or the first element of a list.
const nlohmann::json& preset_object(const std::filesystem::path& path, const nlohmann::json& doc) {
    if (doc.is_array()) {
        if (doc.empty()) bad_file(path, "", "is an empty list of presets");
        if (!doc.front().is_object()) {
            bad_file(path, "", "the first element of the list is not a preset object");
        }
        return doc.front();
    }
    if (!doc.is_object()) bad_file(path, "", "expected a ParaView preset object or a list of them");
    return doc;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

std::vector<std::string> TransferFunction::preset_names() {
    std::vector<std::string> names;
    for (const auto& p : presets()) names.emplace_back(p.name);
    return names;
}

TransferFunction TransferFunction::preset(std::string_view name, double value_min, double value_max,
                                          double opacity_unit) {
    const auto& table = presets();
    const auto it =
        std::find_if(table.begin(), table.end(), [&](const Preset& p) { return p.name == name; });
    if (it == table.end()) {
        throw UsageError("unknown transfer function preset '" + std::string(name) +
                         "' (known: " + preset_list() + ")");
    }
    if (!std::isfinite(value_min) || !std::isfinite(value_max) || value_max < value_min) {
        throw UsageError("transfer function preset '" + std::string(name) + "': value range [" +
                         number_text(value_min) + ", " + number_text(value_max) +
                         "] is not a finite interval");
    }
    const double span = value_max - value_min;
    std::vector<ColorPoint> colors;
    for (const auto& c : it->colors) colors.push_back({value_min + c.t * span, c.r, c.g, c.b});
    std::vector<OpacityPoint> opacities;
    for (const auto& o : it->opacities) {
        opacities.push_back({value_min + o.t * span, o.alpha, o.midpoint, o.sharpness});
    }
    return TransferFunction(std::string(name), std::move(colors), std::move(opacities),
                            opacity_unit);
}

TransferFunction TransferFunction::from_paraview_file(const std::filesystem::path& path,
                                                      double opacity_unit) {
    std::ifstream in(path, std::ios::binary);
    if (!in) bad_file(path, "", "cannot open the transfer function file");
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad()) bad_file(path, "", "cannot read the transfer function file");

    nlohmann::json doc;
    try {
        doc = nlohmann::json::parse(text.str());
    } catch (const nlohmann::json::parse_error& e) {
        bad_file(path, "", std::string("is not valid JSON: ") + e.what());
    }
    const auto& preset = preset_object(path, doc);

    if (!preset.contains("RGBPoints")) {
        bad_file(path, "RGBPoints",
                 "is missing (a ParaView colour map needs RGBPoints [x, r, g, b, ...])");
    }
    ColorInterpolation interpolation;
    if (preset.contains("ColorSpace")) {
        const auto& space = preset["ColorSpace"];
        if (!space.is_string()) bad_file(path, "ColorSpace", "is not a string");
        const std::string name = space.get<std::string>();
        // ParaView's own names; its ColorMaps.json also spells Lab "CIELAB" once.
        if (name == "RGB") {
            interpolation.space = ColorSpace::rgb;
        } else if (name == "HSV") {
            interpolation.space = ColorSpace::hsv;
        } else if (name == "Lab" || name == "CIELAB") {
            interpolation.space = ColorSpace::lab;
        } else if (name == "Diverging") {
            interpolation.space = ColorSpace::diverging;
        } else if (name == "Step") {
            interpolation.space = ColorSpace::step;
        } else if (name == "Lab/CIEDE2000") {
            // Its colours follow a shortest path searched on a CIEDE2000 grid: not done here.
            bad_file(path, "ColorSpace",
                     "\"Lab/CIEDE2000\" is not supported (supported: RGB, HSV, Lab, CIELAB, "
                     "Diverging, Step)");
        } else {
            bad_file(path, "ColorSpace",
                     "\"" + name +
                         "\" is not a known colour space (RGB, HSV, Lab, CIELAB, Diverging, Step)");
        }
    }
    if (preset.contains("HSVWrap")) {
        const auto& wrap = preset["HSVWrap"];
        // ParaView writes it as 0/1; a JSON boolean means the same.
        if (wrap.is_boolean()) {
            interpolation.hsv_wrap = wrap.get<bool>();
        } else if (wrap.is_number_integer() &&
                   (wrap.get<std::int64_t>() == 0 || wrap.get<std::int64_t>() == 1)) {
            interpolation.hsv_wrap = wrap.get<std::int64_t>() == 1;
        } else {
            bad_file(path, "HSVWrap", "must be 0, 1, true or false");
        }
    }
    if (preset.contains("NanColor")) {
        const auto& nan = preset["NanColor"];
        if (!nan.is_array() || nan.size() < 3) {
            bad_file(path, "NanColor", "must be an array [r, g, b] of numbers in [0, 1]");
        }
        std::array<double, 3> c{};
        for (std::size_t i = 0; i < 3; ++i) {
            if (!nan[i].is_number()) {
                bad_file(path, "NanColor", "element " + std::to_string(i) + " is not a number");
            }
            c[i] = nan[i].get<double>();
            if (!(c[i] >= 0 && c[i] <= 1)) {
                bad_file(path, "NanColor",
                         "element " + std::to_string(i) + " = " + number_text(c[i]) +
                             " is outside [0, 1]");
            }
        }
        interpolation.nan_color = c;
    }
    const auto rgb = read_quads(path, preset, "RGBPoints", "(x, r, g, b)");
    std::vector<ColorPoint> colors;
    for (std::size_t i = 0; i < rgb.size(); i += 4) {
        const std::size_t point = i / 4;
        check_unit_range(path, "RGBPoints", point, "r", rgb[i + 1]);
        check_unit_range(path, "RGBPoints", point, "g", rgb[i + 2]);
        check_unit_range(path, "RGBPoints", point, "b", rgb[i + 3]);
        colors.push_back({rgb[i], rgb[i + 1], rgb[i + 2], rgb[i + 3]});
    }

    std::vector<OpacityPoint> opacities;
    if (preset.contains("Points")) {
        const auto pts = read_quads(path, preset, "Points", "(x, alpha, midpoint, sharpness)");
        for (std::size_t i = 0; i < pts.size(); i += 4) {
            const std::size_t point = i / 4;
            check_unit_range(path, "Points", point, "alpha", pts[i + 1]);
            check_unit_range(path, "Points", point, "midpoint", pts[i + 2]);
            check_unit_range(path, "Points", point, "sharpness", pts[i + 3]);
            opacities.push_back({pts[i], pts[i + 1], pts[i + 2], pts[i + 3]});
        }
    } else {
        // ParaView's default scalar opacity: a ramp from 0 to 1 over the colour map's range.
        opacities = {{colors.front().x, 0, 0.5, 0}, {colors.back().x, 1, 0.5, 0}};
    }

    std::string name = path.stem().string();
    if (preset.contains("Name")) {
        if (!preset["Name"].is_string()) bad_file(path, "Name", "is not a string");
        name = preset["Name"].get<std::string>();
    }
    return TransferFunction(std::move(name), std::move(colors), std::move(opacities), opacity_unit,
                            interpolation);
}

namespace {
std::string format_number(double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", v);
    return text;
}
}  // namespace

TfRange window_level_range(double window, double level) {
    if (!std::isfinite(window) || !(window > 0)) {
        throw UsageError("--window " + format_number(window) + ": expected a width > 0");
    }
    if (!std::isfinite(level)) {
        throw UsageError("--level " + format_number(level) + ": expected a finite value");
    }
    return {level - window / 2, level + window / 2};
}

TfRange parse_tf_range(std::string_view text, std::string_view option) {
    const std::string where = std::string(option) + " '" + std::string(text) + "'";
    const auto comma = text.find(',');
    double lo = 0, hi = 0;
    auto number = [&](std::string_view part, double& v) {
        const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), v);
        return ec == std::errc() && end == part.data() + part.size() && std::isfinite(v);
    };
    if (comma == std::string_view::npos || !number(text.substr(0, comma), lo) ||
        !number(text.substr(comma + 1), hi)) {
        throw UsageError(where + ": expected LO,HI (two finite numbers)");
    }
    if (!(lo < hi)) throw UsageError(where + ": LO must be below HI");
    return {lo, hi};
}

std::optional<TfRange> tf_range_from_options(const std::optional<double>& window,
                                             const std::optional<double>& level,
                                             const std::string& tf_range) {
    if (window.has_value() != level.has_value()) {
        throw UsageError(
            "--window and --level go together (the width and centre of the range "
            "the transfer function spans)");
    }
    if (window && !tf_range.empty()) {
        throw UsageError("--tf-range and --window/--level both set the range: give one");
    }
    if (window) return window_level_range(*window, *level);
    if (!tf_range.empty()) return parse_tf_range(tf_range, "--tf-range");
    return std::nullopt;
}

TransferFunction TransferFunction::rescaled(double lo, double hi) const {
    FOVEA_CHECK(std::isfinite(lo) && std::isfinite(hi) && lo <= hi);
    const double x0 = m_colors.front().x, x1 = m_colors.back().x;
    // Through the fraction t, so the ends land exactly on lo and hi.
    auto map = [&](double x) { return x1 > x0 ? lo + (x - x0) / (x1 - x0) * (hi - lo) : lo; };
    std::vector<ColorPoint> colors = m_colors;
    for (auto& c : colors) c.x = map(c.x);
    std::vector<OpacityPoint> opacities = m_opacities;
    for (auto& o : opacities) o.x = map(o.x);
    TransferFunction out(m_name, std::move(colors), std::move(opacities), m_opacity_unit,
                         m_interpolation);
    out.m_labels = m_labels;
    return out;
}

TransferFunction TransferFunction::from_spec(const std::string& spec, double value_min,
                                             double value_max, double opacity_unit,
                                             const std::optional<TfRange>& range) {
    if (spec.rfind(labels_spec_prefix, 0) == 0) {
        const std::string what = spec.substr(labels_spec_prefix.size());
        if (what.empty()) throw UsageError("--labels: expected a label file or 'distinct'");
        return from_labels(
            what == "distinct" ? LabelTable::distinct() : LabelTable::from_file(what),
            opacity_unit);
    }
    const double lo = range ? range->lo : value_min;
    const double hi = range ? range->hi : value_max;
    const auto names = preset_names();
    if (std::find(names.begin(), names.end(), spec) != names.end()) {
        return preset(spec, lo, hi, opacity_unit);
    }
    const std::filesystem::path path(spec);
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (ext == ".json") return from_paraview_file(path, opacity_unit).rescaled(lo, hi);
    throw UsageError("transfer function '" + spec + "' is neither a preset (" + preset_list() +
                     ") nor a ParaView preset file ending in .json");
}

void check_transfer_function_spec(const std::string& spec) {
    // Any value range and unit do: what can fail is the name or the file.
    TransferFunction::from_spec(spec, 0, 1, 1);
}

TransferFunction::TransferFunction(std::string name, std::vector<ColorPoint> colors,
                                   std::vector<OpacityPoint> opacities, double opacity_unit,
                                   ColorInterpolation interpolation)
    : m_name(std::move(name)),
      m_colors(std::move(colors)),
      m_opacities(std::move(opacities)),
      m_opacity_unit(opacity_unit),
      m_interpolation(interpolation) {
    const std::string who = "transfer function '" + m_name + "': ";
    if (!(opacity_unit > 0) || !std::isfinite(opacity_unit)) {
        throw UsageError(who + "opacity unit " + number_text(opacity_unit) +
                         " must be a positive length");
    }
    if (m_colors.empty()) throw UsageError(who + "no colour points");
    if (m_opacities.empty()) throw UsageError(who + "no opacity points");
    // The evaluation's binary search needs sorted points; files are checked with a FormatError
    // naming the key before they get here.
    const auto by_x = [](const auto& a, const auto& b) { return a.x < b.x; };
    if (!std::is_sorted(m_colors.begin(), m_colors.end(), by_x) ||
        !std::is_sorted(m_opacities.begin(), m_opacities.end(), by_x)) {
        throw UsageError(who + "control points must have non-decreasing x");
    }
}

double TransferFunction::opacity(double value) const {
    const std::size_t k = first_not_before(m_opacities, value);
    if (k == 0) return m_opacities.front().alpha;
    if (k == m_opacities.size()) return m_opacities.back().alpha;
    const auto& p0 = m_opacities[k - 1];
    const auto& p1 = m_opacities[k];
    // p0.x < value ≤ p1.x, so the segment has positive width.
    const double s = (value - p0.x) / (p1.x - p0.x);
    return piecewise_segment(s, p0.alpha, p1.alpha, p0.midpoint, p0.sharpness);
}

std::array<double, 3> TransferFunction::blend(std::size_t k, double s) const {
    const auto& c0 = m_colors[k - 1];
    const auto& c1 = m_colors[k];
    const Rgb a = {c0.r, c0.g, c0.b}, b = {c1.r, c1.g, c1.b};
    switch (m_interpolation.space) {
        case ColorSpace::rgb:
            // This form of the blend is exact at both ends, so a control point's colour comes
            // back as written.
            return lerp(a, b, s);
        case ColorSpace::step:
            return b;
        case ColorSpace::hsv: {
            Rgb h0 = rgb_to_hsv(a), h1 = rgb_to_hsv(b);
            if (m_interpolation.hsv_wrap && std::abs(h0[0] - h1[0]) > 0.5) {
                (h0[0] > h1[0] ? h0[0] : h1[0]) -= 1;
            }
            Rgb h = lerp(h0, h1, s);
            if (h[0] < 0) h[0] += 1;
            return hsv_to_rgb(h);
        }
        case ColorSpace::lab:
            return lab_to_rgb(lerp(rgb_to_lab(a), rgb_to_lab(b), s));
        case ColorSpace::diverging:
            return diverging(s, a, b);
    }
    return a;
}

TfSample TransferFunction::evaluate(double value) const {
    if (m_labels) return m_labels->sample(value, m_opacity_unit);
    TfSample out;
    if (std::isnan(value) && m_interpolation.nan_color) {
        const auto& c = *m_interpolation.nan_color;
        out.r = static_cast<float>(c[0]);
        out.g = static_cast<float>(c[1]);
        out.b = static_cast<float>(c[2]);
        out.sigma = to_sigma(opacity(value), m_opacity_unit);
        return out;
    }
    const std::size_t k = first_not_before(m_colors, value);
    // A value exactly on a point takes the point's colour as written. VTK blends the segment
    // that ends there at s = 1 instead, which in HSV, Lab and Diverging is the colour's round
    // trip through that space: off by up to about 1e-5, as VTK's rounded sRGB matrices are not
    // exact inverses.
    if (k == 0 || k == m_colors.size() || m_colors[k].x == value) {
        const auto& c = k == m_colors.size() ? m_colors.back() : m_colors[k];
        out.r = static_cast<float>(c.r);
        out.g = static_cast<float>(c.g);
        out.b = static_cast<float>(c.b);
    } else {
        const double s = (value - m_colors[k - 1].x) / (m_colors[k].x - m_colors[k - 1].x);
        const auto c = blend(k, s);
        out.r = static_cast<float>(c[0]);
        out.g = static_cast<float>(c[1]);
        out.b = static_cast<float>(c[2]);
    }
    out.sigma = to_sigma(opacity(value), m_opacity_unit);
    return out;
}

// ---------------------------------------------------------------------------------------------
// Colour spaces, window presets, labels.

std::string_view color_space_name(ColorSpace space) {
    switch (space) {
        case ColorSpace::rgb:
            return "RGB";
        case ColorSpace::hsv:
            return "HSV";
        case ColorSpace::lab:
            return "Lab";
        case ColorSpace::diverging:
            return "Diverging";
        case ColorSpace::step:
            return "Step";
    }
    return "RGB";
}

const std::vector<WindowPreset>& window_presets() {
    // 3D Slicer's CT window/level presets, Modules/Loadable/Volumes/Resources/
    // VolumeDisplayPresets.json (CT-Brain, CT-Bone, CT-Lung, CT-Abdomen), in Hounsfield units.
    static const std::vector<WindowPreset> table = {
        {"ct-brain", 100, 50},
        {"ct-bone", 1000, 400},
        {"ct-lung", 1400, -500},
        {"ct-abdomen", 350, 40},
    };
    return table;
}

std::string window_preset_list() {
    std::string list;
    for (const auto& p : window_presets()) {
        if (!list.empty()) list += ", ";
        list += std::string(p.name) + " (W " + format_number(p.window) + ", L " +
                format_number(p.level) + ")";
    }
    return list;
}

TfRange window_preset_range(std::string_view name) {
    for (const auto& p : window_presets()) {
        if (p.name == name) return window_level_range(p.window, p.level);
    }
    throw UsageError("--window-preset '" + std::string(name) +
                     "': unknown (known: " + window_preset_list() + ")");
}

namespace {

/// Splits a label-file line into fields: blanks separate, "double quotes" hold one field
/// (ITK-SNAP's names), `#` outside quotes ends the line. False for an unclosed quote.
bool split_fields(std::string_view line, std::vector<std::string>& fields, bool& quoted) {
    fields.clear();
    quoted = false;
    std::size_t i = 0;
    while (i < line.size()) {
        const char c = line[i];
        if (c == ' ' || c == '\t' || c == '\r') {
            ++i;
        } else if (c == '#') {
            break;
        } else if (c == '"') {
            const auto end = line.find('"', i + 1);
            if (end == std::string_view::npos) return false;
            fields.emplace_back(line.substr(i + 1, end - i - 1));
            quoted = true;
            i = end + 1;
        } else {
            std::size_t j = i;
            while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r' &&
                   line[j] != '#') {
                ++j;
            }
            fields.emplace_back(line.substr(i, j - i));
            i = j;
        }
    }
    return true;
}

template <class T>
bool parse_number(const std::string& text, T& v) {
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
    return ec == std::errc() && end == text.data() + text.size();
}

}  // namespace

LabelTable LabelTable::from_file(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw FormatError(path.string() + ": cannot open the label file");
    enum class Kind { unknown, freesurfer, itksnap } kind = Kind::unknown;
    LabelTable table;
    std::string line;
    std::vector<std::string> f;
    std::size_t number = 0;
    // Label values beyond this would make a baked table of absurd size; both formats use far
    // smaller ones (FreeSurfer's largest is 14175).
    constexpr std::int64_t max_label = std::int64_t{1} << 24;
    while (std::getline(in, line)) {
        ++number;
        const std::string where = path.string() + ":" + std::to_string(number) + ": ";
        bool quoted = false;
        if (!split_fields(line, f, quoted)) throw FormatError(where + "unclosed quote");
        if (f.empty()) continue;
        if (kind == Kind::unknown) {
            // ITK-SNAP's lines are seven numbers and a quoted name; FreeSurfer's a value and
            // a bare name, then the colour.
            double probe = 0;
            kind = quoted || (f.size() == 8 && parse_number(f[1], probe)) ? Kind::itksnap
                                                                          : Kind::freesurfer;
            table.m_kind =
                kind == Kind::itksnap ? "ITK-SNAP label description" : "FreeSurfer colour table";
        }
        Entry e;
        int rgb[3] = {0, 0, 0};
        auto channel = [&](const std::string& text, const char* what, int& v) {
            if (!parse_number(text, v) || v < 0 || v > 255) {
                throw FormatError(where + what + " '" + text + "' is not an integer in 0..255");
            }
        };
        if (kind == Kind::freesurfer) {
            if (f.size() != 6) {
                throw FormatError(where +
                                  "expected 'value name R G B A' (6 fields, as in "
                                  "FreeSurferColorLUT.txt), found " +
                                  std::to_string(f.size()));
            }
            if (!parse_number(f[0], e.value)) {
                throw FormatError(where + "label value '" + f[0] + "' is not an integer");
            }
            e.name = f[1];
            channel(f[2], "R", rgb[0]);
            channel(f[3], "G", rgb[1]);
            channel(f[4], "B", rgb[2]);
            int transparency = 0;
            channel(f[5], "A", transparency);
            // FreeSurfer's fourth channel is a transparency (its colortab stores 255 − A as
            // alpha): the shipped table has 0, opaque, everywhere.
            e.alpha = 1 - transparency / 255.0;
        } else {
            if (f.size() != 8 || !quoted) {
                throw FormatError(where +
                                  "expected 'IDX R G B A VIS MSH \"LABEL\"' (8 fields, "
                                  "as ITK-SNAP writes them), found " +
                                  std::to_string(f.size()));
            }
            if (!parse_number(f[0], e.value)) {
                throw FormatError(where + "label index '" + f[0] + "' is not an integer");
            }
            channel(f[1], "R", rgb[0]);
            channel(f[2], "G", rgb[1]);
            channel(f[3], "B", rgb[2]);
            double alpha = 0;
            if (!parse_number(f[4], alpha) || !(alpha >= 0 && alpha <= 1)) {
                throw FormatError(where + "A '" + f[4] + "' is not a number in [0, 1]");
            }
            int visible = 0, mesh = 0;
            if (!parse_number(f[5], visible) || (visible != 0 && visible != 1)) {
                throw FormatError(where + "VIS '" + f[5] + "' is not 0 or 1");
            }
            if (!parse_number(f[6], mesh) || (mesh != 0 && mesh != 1)) {
                throw FormatError(where + "MSH '" + f[6] + "' is not 0 or 1");
            }
            e.alpha = visible ? alpha : 0;
            e.name = f[7];
        }
        if (e.value < -max_label || e.value > max_label) {
            throw FormatError(where + "label value " + std::to_string(e.value) + " is outside ±" +
                              std::to_string(max_label));
        }
        e.r = rgb[0] / 255.0;
        e.g = rgb[1] / 255.0;
        e.b = rgb[2] / 255.0;
        table.m_entries.push_back(std::move(e));
        // A line number for the duplicate check below.
        table.m_lines.push_back(number);
    }
    if (in.bad()) throw FormatError(path.string() + ": cannot read the label file");
    if (table.m_entries.empty()) {
        throw FormatError(path.string() +
                          ": no label lines (expected a FreeSurfer colour table "
                          "or an ITK-SNAP label description)");
    }
    std::vector<std::size_t> order(table.m_entries.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        return table.m_entries[a].value < table.m_entries[b].value;
    });
    std::vector<Entry> sorted;
    sorted.reserve(order.size());
    for (std::size_t i = 0; i < order.size(); ++i) {
        if (i > 0 && table.m_entries[order[i]].value == table.m_entries[order[i - 1]].value) {
            throw FormatError(path.string() + ":" + std::to_string(table.m_lines[order[i]]) +
                              ": label value " + std::to_string(table.m_entries[order[i]].value) +
                              " was already given on line " +
                              std::to_string(table.m_lines[order[i - 1]]));
        }
        sorted.push_back(table.m_entries[order[i]]);
    }
    table.m_entries = std::move(sorted);
    table.m_lines.clear();
    return table;
}

LabelTable LabelTable::distinct() {
    LabelTable table;
    table.m_distinct = true;
    table.m_kind = "distinct colours";
    return table;
}

std::optional<LabelTable::Entry> LabelTable::entry(std::int64_t value) const {
    if (value == 0) return std::nullopt;
    if (m_distinct) {
        // Golden-ratio hue steps spread any run of consecutive values round the circle; three
        // brightnesses in turn separate values whose hues land close.
        const double phi = 0.6180339887498949;
        const double turns = static_cast<double>(value) * phi;
        const double hue = turns - std::floor(turns);
        const std::int64_t band = ((value % 3) + 3) % 3;
        const Rgb c = hsv_to_rgb({hue, 0.75, 1.0 - 0.2 * static_cast<double>(band)});
        return Entry{value, "", c[0], c[1], c[2], 1};
    }
    const auto it = std::lower_bound(m_entries.begin(), m_entries.end(), value,
                                     [](const Entry& e, std::int64_t v) { return e.value < v; });
    if (it == m_entries.end() || it->value != value) return std::nullopt;
    return *it;
}

TfSample LabelTable::sample(double value, double opacity_unit) const {
    TfSample out;
    // Values far outside any label (and NaN) take the unknown colour; 2^53 keeps the cast exact.
    const double rounded = std::round(value);
    if (!(std::abs(rounded) < 9007199254740992.0)) {
        out.r = out.g = out.b = static_cast<float>(unknown_color[0]);
        out.sigma = to_sigma(unknown_alpha, opacity_unit);
        return out;
    }
    const auto label = static_cast<std::int64_t>(rounded);
    if (label == 0) return out;  // unlabelled: transparent
    if (const auto e = entry(label)) {
        out.r = static_cast<float>(e->r);
        out.g = static_cast<float>(e->g);
        out.b = static_cast<float>(e->b);
        out.sigma = to_sigma(e->alpha, opacity_unit);
        return out;
    }
    out.r = static_cast<float>(unknown_color[0]);
    out.g = static_cast<float>(unknown_color[1]);
    out.b = static_cast<float>(unknown_color[2]);
    out.sigma = to_sigma(unknown_alpha, opacity_unit);
    return out;
}

TransferFunction TransferFunction::from_labels(LabelTable labels, double opacity_unit) {
    // The points only satisfy the invariants (and give a colour bar its ends); evaluate() goes
    // to the table.
    TransferFunction tf("labels (" + labels.kind() + ")", {{0, 0, 0, 0}, {1, 1, 1, 1}},
                        {{0, 0, 0.5, 0}, {1, 1, 0.5, 0}}, opacity_unit);
    tf.m_labels = std::make_shared<const LabelTable>(std::move(labels));
    return tf;
}

// ---------------------------------------------------------------------------------------------

BakedTransferFunction::BakedTransferFunction(const TransferFunction& tf, double value_min,
                                             double value_max, bool integer_values,
                                             int float_bins) {
    if (!std::isfinite(value_min) || !std::isfinite(value_max) || value_max < value_min ||
        !std::isfinite(value_max - value_min)) {
        throw UsageError("baked transfer function: value range [" + number_text(value_min) + ", " +
                         number_text(value_max) + "] is not a finite interval");
    }
    if (integer_values) {
        // One entry per integer: entry k is the value min + k, found by rounding.
        const double lo = std::round(value_min);
        const double hi = std::round(value_max);
        const double entries = hi - lo + 1;
        if (entries > static_cast<double>(max_table_entries)) {
            throw UsageError("baked transfer function: integer range [" + number_text(lo) + ", " +
                             number_text(hi) + "] needs more than " +
                             std::to_string(max_table_entries) + " table entries");
        }
        m_min = lo;
        m_scale = 1;
        m_table.resize(static_cast<std::size_t>(entries));
        for (std::size_t k = 0; k < m_table.size(); ++k) {
            m_table[k] = tf.evaluate(lo + static_cast<double>(k));
        }
    } else if (value_max == value_min) {
        // A constant data set: every value maps to the one entry (the scale of 0 sends any
        // finite value to index 0).
        m_min = value_min;
        m_scale = 0;
        m_table = {tf.evaluate(value_min)};
    } else {
        if (float_bins < 2 || static_cast<std::size_t>(float_bins) > max_table_entries) {
            throw UsageError("baked transfer function: " + std::to_string(float_bins) +
                             " float bins is outside [2, " + std::to_string(max_table_entries) +
                             "]");
        }
        // Bin i holds the value min + i·step; lookup rounds to the nearest bin.
        const double step = (value_max - value_min) / (float_bins - 1);
        m_min = value_min;
        m_scale = (float_bins - 1) / (value_max - value_min);
        m_table.resize(static_cast<std::size_t>(float_bins));
        for (std::size_t i = 0; i < m_table.size(); ++i) {
            m_table[i] = tf.evaluate(value_min + static_cast<double>(i) * step);
        }
    }
    m_last_index = static_cast<double>(m_table.size() - 1);
    if (tf.labels()) {
        // Appended after the value entries, so index(value) never reaches it.
        TfSample grey;
        grey.r = grey.g = grey.b = static_cast<float>(LabelTable::coarse_color[0]);
        grey.sigma = to_sigma(LabelTable::coarse_alpha, tf.opacity_unit());
        m_coarse_entry = m_table.size();
        m_table.push_back(grey);
    }
}

}  // namespace fovea::client
