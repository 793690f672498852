#pragma once
// Transfer functions: a data value → colour and extinction (DESIGN.md §4, issue 4).
//
// Colour is interpolated between RGBPoints in a colour space (RGB, HSV, CIELAB, Moreland's
// diverging Msh, or steps: ParaView's "ColorSpace", computed as vtkColorTransferFunction does);
// opacity follows ParaView's scalar
// opacity function (Points: x, α, midpoint, sharpness; midpoint 0.5 and sharpness 0 are
// linear), and α is the opacity of one opacity unit u of material (ParaView's "scalar opacity
// unit distance"), so the extinction is σ = −ln(1 − α) / u per unit length (α clamped below
// 1). A preset, or a ParaView JSON preset file rescaled as ParaView does, is laid over the data
// set's value range unless a window/level or an explicit range says otherwise.

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace fovea::client {

/// Colour (linear RGB in [0, 1]) and extinction σ (per unit of world length, e.g. per mm).
struct TfSample {
    float r = 0, g = 0, b = 0;
    float sigma = 0;
    bool operator==(const TfSample&) const = default;
};

/// A control point of the colour function.
struct ColorPoint {
    double x = 0;
    double r = 0, g = 0, b = 0;
};
/// How colours are interpolated between two colour points, as ParaView's "ColorSpace" and
/// vtkColorTransferFunction: linearly in sRGB, HSV or CIELAB (D65 white, VTK's constants),
/// diverging (Moreland's Msh with a white midpoint between distinct saturated colours), or
/// step (a segment takes the colour of its right point).
enum class ColorSpace { rgb, hsv, lab, diverging, step };
/// ParaView's name of a colour space: "RGB", "HSV", "Lab", "Diverging", "Step".
std::string_view color_space_name(ColorSpace space);

/// The colour-space settings of a transfer function (ParaView's ColorSpace, HSVWrap, NanColor).
struct ColorInterpolation {
    ColorSpace space = ColorSpace::rgb;
    /// HSV only: take the shorter way round the hue circle (through red) when the two hues are
    /// more than half a turn apart; off, as ParaView applies a preset without "HSVWrap".
    bool hsv_wrap = false;
    /// The colour of NaN (ParaView's "NanColor"); none: the first point's colour.
    std::optional<std::array<double, 3>> nan_color;
    bool operator==(const ColorInterpolation&) const = default;
};

/// Colours for a label volume, drawn by value and never interpolated: an integer value maps
/// to its entry's colour and opacity. Value 0 (unlabelled) is always transparent; a value
/// without an entry is drawn in `unknown_color` (mid grey) at `unknown_alpha`.
class LabelTable {
  public:
    struct Entry {
        std::int64_t value = 0;
        std::string name;
        double r = 0, g = 0, b = 0;  ///< [0, 1]
        double alpha = 1;            ///< [0, 1], per opacity unit
    };
    static constexpr std::array<double, 3> unknown_color = {0.5, 0.5, 0.5};
    static constexpr double unknown_alpha = 0.5;
    /// A coarse super-voxel's (BakedTransferFunction::index(value, side)): a darker grey, so
    /// "not yet resolved" reads apart from "no such label".
    static constexpr std::array<double, 3> coarse_color = {0.3, 0.3, 0.3};
    static constexpr double coarse_alpha = 0.5;

    /// A FreeSurfer colour table (FreeSurferColorLUT.txt: `value name R G B A` lines, R G B
    /// and the transparency A in 0..255, A = 0 opaque) or an ITK-SNAP label description file
    /// (`IDX -R- -G- -B- -A-- VIS MSH "LABEL"`: R G B in 0..255, A in [0, 1], VIS 0 hides the
    /// label), told apart by their content; `#` starts a comment. Throws common::FormatError
    /// naming the file and the line for a malformed line, a value given twice, or a file with
    /// no entries.
    static LabelTable from_file(const std::filesystem::path& path);
    /// Distinct colours without a file: value v gets the hue v·φ (golden ratio) round the
    /// circle, so neighbouring values are far apart in hue, at one of three brightnesses.
    static LabelTable distinct();

    /// The colour and opacity of a label value (round(value) is the label).
    TfSample sample(double value, double opacity_unit) const;
    /// The entry of a value, or none (value 0 and values without an entry; distinct: any
    /// value other than 0 has one).
    std::optional<Entry> entry(std::int64_t value) const;
    bool is_distinct() const { return m_distinct; }
    /// The file's entries sorted by value (empty for distinct()).
    const std::vector<Entry>& entries() const { return m_entries; }
    /// "FreeSurfer colour table", "ITK-SNAP label description" or "distinct colours".
    const std::string& kind() const { return m_kind; }

  private:
    std::vector<Entry> m_entries;
    std::vector<std::size_t> m_lines;  // while reading: each entry's line, for errors
    bool m_distinct = false;
    std::string m_kind;
};

/// The transfer-function spec prefix of a label volume: "labels:FILE" or "labels:distinct".
inline constexpr std::string_view labels_spec_prefix = "labels:";

/// A control point of the opacity function, as in ParaView / vtkPiecewiseFunction.
struct OpacityPoint {
    double x = 0;
    double alpha = 0;
    /// [0, 1]: where between this point and the next α is halfway (0 and 1 are moved 1e-5
    /// inside, as VTK does)
    double midpoint = 0.5;
    double sharpness = 0;  ///< [0, 1]: 0 linear, 1 a step at the midpoint
};

/// The data values a transfer function is laid over: the preset's ends, or a ParaView file's
/// colour points rescaled onto it, sit at lo and hi; values outside take the end points.
struct TfRange {
    double lo = 0, hi = 1;
    bool operator==(const TfRange&) const = default;
};
/// A named CT window of 3D Slicer (Modules/Loadable/Volumes/Resources/VolumeDisplayPresets.json).
struct WindowPreset {
    std::string_view name;  ///< as --window-preset takes it: "ct-brain", …
    double window = 0, level = 0;
};
/// ct-brain (W 100, L 50), ct-bone (1000, 400), ct-lung (1400, −500), ct-abdomen (350, 40).
const std::vector<WindowPreset>& window_presets();
/// The range of a named window preset; throws common::UsageError naming the known ones.
TfRange window_preset_range(std::string_view name);
/// "ct-brain (W 100, L 50), ct-bone (…), …" for help texts and errors.
std::string window_preset_list();

/// A radiologist's window W and level L: [L − W/2, L + W/2]. Throws common::UsageError naming
/// the options unless both are finite and W > 0.
TfRange window_level_range(double window, double level);
/// "LO,HI" (finite, LO < HI) for `option`; throws common::UsageError naming it otherwise.
TfRange parse_tf_range(std::string_view text, std::string_view option);
/// The range the front ends' `--window W --level L` or `--tf-range LO,HI` ask for (none:
/// the data's). Throws common::UsageError for one of W, L without the other, both kinds at
/// once, or a bad value.
std::optional<TfRange> tf_range_from_options(const std::optional<double>& window,
                                             const std::optional<double>& level,
                                             const std::string& tf_range);

/// A colour function and an opacity function over data values; immutable once built, so one
/// object may be shared by render threads.
class TransferFunction {
  public:
    /// The preset names: "grayscale", "mri-brain", "ct-bone", "ct-soft-tissue" (at least).
    static std::vector<std::string> preset_names();
    /// A preset stretched over [value_min, value_max]. `opacity_unit` > 0 in world units.
    /// Throws common::UsageError for an unknown name (listing the known ones) or a range that
    /// is not finite or has value_max < value_min.
    static TransferFunction preset(std::string_view name, double value_min, double value_max,
                                   double opacity_unit);
    /// A ParaView colour-map preset file (JSON: a list of presets or one object, the first is
    /// used): "RGBPoints" [x, r, g, b, …] required; "ColorSpace" optional ("RGB", the
    /// default, "HSV", "Lab" or "CIELAB", "Diverging", "Step"), "HSVWrap" and "NanColor"
    /// [r, g, b] optional; "Points" [x, α, midpoint, sharpness, …]
    /// optional (default: α rising linearly from 0 to 1 over the RGBPoints' x range); "Name"
    /// optional. Throws common::FormatError naming the file and the key that is wrong.
    static TransferFunction from_paraview_file(const std::filesystem::path& path,
                                               double opacity_unit);
    /// A label transfer function: colours by value from `labels` (see LabelTable).
    static TransferFunction from_labels(LabelTable labels, double opacity_unit);
    /// `spec` is a preset name, a path to a .json file, or "labels:FILE" / "labels:distinct"
    /// (from_labels with LabelTable::from_file or distinct(); no range applies), laid over `range`
    /// when given, else over the data's [value_min, value_max]: a preset is stretched over it, a
    /// ParaView file rescaled onto it (as ParaView applies a preset to a data range).
    static TransferFunction from_spec(const std::string& spec, double value_min, double value_max,
                                      double opacity_unit,
                                      const std::optional<TfRange>& range = std::nullopt);

    /// The same function with the colour points' x range [x_first, x_last] mapped linearly onto
    /// [lo, hi] and the opacity points moved by the same map — ParaView's "rescale to range".
    /// A function whose colour points share one x is moved to lo. lo <= hi, both finite.
    TransferFunction rescaled(double lo, double hi) const;

    /// Points sorted by x (non-decreasing), at least one of each; throws common::UsageError
    /// otherwise or for an `opacity_unit` that is not a positive finite length.
    TransferFunction(std::string name, std::vector<ColorPoint> colors,
                     std::vector<OpacityPoint> opacities, double opacity_unit,
                     ColorInterpolation interpolation = {});

    /// Colour and σ at a data value (values outside the points clamp to the end points).
    TfSample evaluate(double value) const;
    /// ParaView's opacity α at a value, before the conversion to σ.
    double opacity(double value) const;

    const std::string& name() const { return m_name; }
    double opacity_unit() const { return m_opacity_unit; }
    const std::vector<ColorPoint>& colors() const { return m_colors; }
    const std::vector<OpacityPoint>& opacities() const { return m_opacities; }
    const ColorInterpolation& interpolation() const { return m_interpolation; }
    /// The label table of a label transfer function (from_labels), else null. Such a function
    /// maps round(value) to its label's colour and opacity; colors() and opacities() then
    /// hold only a placeholder ramp.
    const LabelTable* labels() const { return m_labels.get(); }

  private:
    /// The colour between colour points k − 1 and k at the fraction s ∈ (0, 1].
    std::array<double, 3> blend(std::size_t k, double s) const;

    std::string m_name;
    std::vector<ColorPoint> m_colors;
    std::vector<OpacityPoint> m_opacities;
    double m_opacity_unit = 1;
    ColorInterpolation m_interpolation;
    std::shared_ptr<const LabelTable> m_labels;  // shared: copies of the function are cheap
};

/// Throws common::UsageError (unknown preset, not .json, empty "labels:") or common::FormatError (a
/// file that does not load, naming it and the key) unless `spec` names a transfer function that
/// TransferFunction::from_spec accepts: front ends call it before they connect.
void check_transfer_function_spec(const std::string& spec);

/// A transfer function baked into a table for one data set, so a render looks values up
/// instead of evaluating curves: one entry per integer value for integer data, or
/// `float_bins` bins over [value_min, value_max] (nearest) for float data (a label transfer
/// function needs integer_values, so each label keeps its own entry; renderers look its
/// values up with the leaf's side, index(value, side), so coarse super-voxels show grey).
/// Every renderer
/// looks values up here, so they agree exactly on what a value means.
class BakedTransferFunction {
  public:
    /// Integer data: entries for round(value_min) … round(value_max), at most 2^20 of them.
    /// Float data: `float_bins` ∈ [2, 2^20] bins, bin i at value_min + i·(max − min)/(bins − 1).
    /// A range with max == min gives one entry. Throws common::UsageError for a range that is
    /// not finite, reversed, or too large, or a bin count outside its range.
    BakedTransferFunction(const TransferFunction& tf, double value_min, double value_max,
                          bool integer_values, int float_bins = 4096);
    /// The sample for a data value (clamped into the table's range).
    const TfSample& lookup(double value) const { return m_table[index(value)]; }
    /// The table entry a data value uses: equal entries shade alike.
    std::size_t index(double value) const {
        double i = (value - m_min) * m_scale + 0.5;
        if (!(i >= 0)) i = 0;                    // also catches NaN
        if (i > m_last_index) i = m_last_index;  // before the cast: +inf or huge values
        return static_cast<std::size_t>(i);
    }
    const TfSample& at(std::size_t index) const { return m_table[index]; }
    /// The entries, with the coarse entry of a label function (see index(value, side)).
    std::size_t size() const { return m_table.size(); }

    /// The entry for a value held by a leaf `side` voxels wide. For a label function a coarse
    /// leaf (side > 1) that is not transparent takes the coarse entry: grey, as its value is
    /// the mean of the labels beneath it, not a label. Otherwise index(value).
    std::size_t index(double value, std::int64_t side) const {
        const std::size_t i = index(value);
        return side > 1 && m_coarse_entry != 0 && m_table[i].sigma != 0 ? m_coarse_entry : i;
    }
    const TfSample& lookup(double value, std::int64_t side) const {
        return m_table[index(value, side)];
    }
    /// `entry` (an index(value)) as a leaf `side` voxels wide draws it.
    std::size_t entry_at_side(std::size_t entry, std::int64_t side) const {
        return side > 1 && m_coarse_entry != 0 && m_table[entry].sigma != 0 ? m_coarse_entry
                                                                            : entry;
    }
    /// True for a label function: renderers must know each leaf's side (index(value, side)).
    bool draws_coarse_apart() const { return m_coarse_entry != 0; }

  private:
    double m_min = 0;
    double m_scale = 1;
    double m_last_index = 0;         ///< the last value entry, as a double to clamp before the cast
    std::size_t m_coarse_entry = 0;  ///< label functions: the entry after the values; else 0
    std::vector<TfSample> m_table;
};

}  // namespace fovea::client
