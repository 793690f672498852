#pragma once
// Transfer functions: a data value → colour and extinction (DESIGN.md §4, issue 4).
//
// Colour is piecewise linear in RGB between RGBPoints; opacity follows ParaView's scalar
// opacity function (Points: x, α, midpoint, sharpness; midpoint 0.5 and sharpness 0 are
// linear), and α is the opacity of one opacity unit u of material (ParaView's "scalar opacity
// unit distance"), so the extinction is σ = −ln(1 − α) / u per unit length (α clamped below
// 1). A preset, or a ParaView JSON preset file rescaled as ParaView does, is laid over the data
// set's value range unless a window/level or an explicit range says otherwise.

#include <cstddef>
#include <filesystem>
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
    /// used): "RGBPoints" [x, r, g, b, …] required; "Points" [x, α, midpoint, sharpness, …]
    /// optional (default: α rising linearly from 0 to 1 over the RGBPoints' x range); "Name"
    /// optional. Throws common::FormatError naming the file and the key that is wrong.
    static TransferFunction from_paraview_file(const std::filesystem::path& path,
                                               double opacity_unit);
    /// `spec` is a preset name or a path to a .json file, laid over `range` when given, else
    /// over the data's [value_min, value_max]: a preset is stretched over it, a ParaView file
    /// rescaled onto it (as ParaView applies a preset to a data range).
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
                     std::vector<OpacityPoint> opacities, double opacity_unit);

    /// Colour and σ at a data value (values outside the points clamp to the end points).
    TfSample evaluate(double value) const;
    /// ParaView's opacity α at a value, before the conversion to σ.
    double opacity(double value) const;

    const std::string& name() const { return m_name; }
    double opacity_unit() const { return m_opacity_unit; }
    const std::vector<ColorPoint>& colors() const { return m_colors; }
    const std::vector<OpacityPoint>& opacities() const { return m_opacities; }

  private:
    std::string m_name;
    std::vector<ColorPoint> m_colors;
    std::vector<OpacityPoint> m_opacities;
    double m_opacity_unit = 1;
};

/// Throws common::UsageError (unknown preset, not .json) or common::FormatError (a file that
/// does not load, naming it and the key) unless `spec` names a transfer function that
/// TransferFunction::from_spec accepts: front ends call it before they connect.
void check_transfer_function_spec(const std::string& spec);

/// A transfer function baked into a table for one data set, so a render looks values up
/// instead of evaluating curves: one entry per integer value for integer data, or
/// `float_bins` bins over [value_min, value_max] (nearest) for float data. Every renderer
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
    std::size_t size() const { return m_table.size(); }

  private:
    double m_min = 0;
    double m_scale = 1;
    double m_last_index = 0;  ///< size() − 1, as a double to clamp before the cast
    std::vector<TfSample> m_table;
};

}  // namespace fovea::client
