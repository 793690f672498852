#include "client/render/transfer_function.hpp"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cmath>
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
    // ColorSpace (Diverging, Lab, HSV, ...) is read by ParaView to interpolate between the
    // points; here colours are always interpolated in linear RGB, which agrees at the points
    // and differs slightly between them.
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
    return TransferFunction(std::move(name), std::move(colors), std::move(opacities), opacity_unit);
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
        throw UsageError("--window and --level go together (the width and centre of the range "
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
    return TransferFunction(m_name, std::move(colors), std::move(opacities), m_opacity_unit);
}

TransferFunction TransferFunction::from_spec(const std::string& spec, double value_min,
                                             double value_max, double opacity_unit,
                                             const std::optional<TfRange>& range) {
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
                                   std::vector<OpacityPoint> opacities, double opacity_unit)
    : m_name(std::move(name)),
      m_colors(std::move(colors)),
      m_opacities(std::move(opacities)),
      m_opacity_unit(opacity_unit) {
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

TfSample TransferFunction::evaluate(double value) const {
    TfSample out;
    const std::size_t k = first_not_before(m_colors, value);
    if (k == 0 || k == m_colors.size()) {
        const auto& c = k == 0 ? m_colors.front() : m_colors.back();
        out.r = static_cast<float>(c.r);
        out.g = static_cast<float>(c.g);
        out.b = static_cast<float>(c.b);
    } else {
        const auto& c0 = m_colors[k - 1];
        const auto& c1 = m_colors[k];
        const double s = (value - c0.x) / (c1.x - c0.x);
        // This form of the blend is exact at both ends, so a control point's colour comes
        // back as written.
        out.r = static_cast<float>((1 - s) * c0.r + s * c1.r);
        out.g = static_cast<float>((1 - s) * c0.g + s * c1.g);
        out.b = static_cast<float>((1 - s) * c0.b + s * c1.b);
    }
    out.sigma = to_sigma(opacity(value), m_opacity_unit);
    return out;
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
}

}  // namespace fovea::client
