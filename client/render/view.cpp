#include "client/render/view.hpp"

#include <algorithm>
#include <cmath>

#include "common/util/errors.hpp"

namespace fovea::client {

using namespace fovea::common;

ViewAxis parse_view(std::string_view text) {
    if (text == "+x" || text == "x") return ViewAxis::pos_x;
    if (text == "-x") return ViewAxis::neg_x;
    if (text == "+y" || text == "y") return ViewAxis::pos_y;
    if (text == "-y") return ViewAxis::neg_y;
    if (text == "+z" || text == "z") return ViewAxis::pos_z;
    if (text == "-z") return ViewAxis::neg_z;
    throw UsageError("--view '" + std::string(text) + "': expected +x, -x, +y, -y, +z or -z");
}

std::string to_string(ViewAxis view) {
    static const char* names[] = {"+x", "-x", "+y", "-y", "+z", "-z"};
    return names[static_cast<int>(view)];
}

ViewFrame view_frame(ViewAxis view) {
    // right = view × up with up = +z for the x and y views, +y for the z views.
    switch (view) {
        case ViewAxis::pos_x:
            return {0, +1, 1, -1, 2};
        case ViewAxis::neg_x:
            return {0, -1, 1, +1, 2};
        case ViewAxis::pos_y:
            return {1, +1, 0, +1, 2};
        case ViewAxis::neg_y:
            return {1, -1, 0, -1, 2};
        case ViewAxis::pos_z:
            return {2, +1, 0, -1, 1};
        case ViewAxis::neg_z:
            return {2, -1, 0, +1, 1};
    }
    return {};
}

Emphasis parse_emphasis(std::string_view text) {
    Emphasis e;
    std::size_t start = 0;
    while (start <= text.size()) {
        const std::size_t comma = text.find(',', start);
        const std::string item(text.substr(start, comma == text.npos ? text.npos : comma - start));
        start = comma == text.npos ? text.size() + 1 : comma + 1;
        if (item.empty()) continue;
        const auto eq = item.find('=');
        const std::string key = item.substr(0, eq);
        const bool has_value = eq != std::string::npos;
        double value = 0;
        if (has_value) {
            try {
                std::size_t used = 0;
                value = std::stod(item.substr(eq + 1), &used);
                if (used != item.size() - eq - 1 || !std::isfinite(value)) throw std::exception();
            } catch (const std::exception&) {
                throw UsageError("--emphasis item '" + item + "': the value is not a number");
            }
        }
        if (key == "on" && !has_value) {
            e.enabled = true;
        } else if (key == "off" && !has_value) {
            e = Emphasis{};
        } else if (key == "gain" && has_value && value >= 0) {
            e.enabled = true;
            e.gain = value;
        } else if (key == "radius" && has_value && value > 0) {
            e.enabled = true;
            e.radius_mm = value;
        } else if (key == "translucent" && (!has_value || (value >= 0 && value <= 1))) {
            e.translucent = true;
            if (has_value) e.occluder_factor = value;
        } else if (key == "cutaway" && (!has_value || value > 0)) {
            e.cutaway = true;
            if (has_value) e.cutaway_radius_mm = value;
        } else {
            throw UsageError("--emphasis item '" + item +
                             "': expected on, off, gain=G (>= 0), radius=MM (> 0), "
                             "translucent[=F in 0..1] or cutaway[=MM]");
        }
    }
    return e;
}

ViewGeometry::ViewGeometry(const Dims3& dims, const Vec3& spacing, ViewAxis view, int size)
    : m_frame(view_frame(view)) {
    m_columns_right = dims[m_frame.right_axis];
    m_columns_up = dims[m_frame.up_axis];
    const double phys_right = double(m_columns_right) * spacing[m_frame.right_axis];
    const double phys_up = double(m_columns_up) * spacing[m_frame.up_axis];
    const double longest = std::max(phys_right, phys_up);
    const double n =
        size > 0 ? double(size) : double(phys_right >= phys_up ? m_columns_right : m_columns_up);
    m_width = std::max(1, static_cast<int>(std::lround(n * phys_right / longest)));
    m_height = std::max(1, static_cast<int>(std::lround(n * phys_up / longest)));
}

std::pair<std::int64_t, std::int64_t> ViewGeometry::column_of_pixel(int x, int y) const {
    const auto cr = std::min<std::int64_t>(
        m_columns_right - 1,
        static_cast<std::int64_t>((x + 0.5) * double(m_columns_right) / m_width));
    const auto cu = std::min<std::int64_t>(
        m_columns_up - 1, static_cast<std::int64_t>((y + 0.5) * double(m_columns_up) / m_height));
    const std::int64_t ir = m_frame.right_sign > 0 ? cr : m_columns_right - 1 - cr;
    return {ir, m_columns_up - 1 - cu};
}

double emphasis_weight(const Emphasis& e, const ViewFrame& frame, const Vec3& spacing,
                       const FoveaPoint<3>& fovea, const Position3& origin, std::int64_t side) {
    if (!e.any()) return 1.0;
    double d2 = 0, across2 = 0;
    for (int i = 0; i < 3; ++i) {
        const double di = (double(origin[i]) + 0.5 * double(side) - fovea[i]) * spacing[i];
        d2 += di * di;
        if (i != frame.axis) across2 += di * di;
    }
    double w = 1.0;
    if (e.enabled) w *= 1.0 + (e.gain - 1.0) * std::exp(-d2 / (2 * e.radius_mm * e.radius_mm));
    if ((e.translucent || e.cutaway) && is_near(frame, fovea, origin, side)) {
        if (e.translucent) w *= e.occluder_factor;
        if (e.cutaway && across2 < e.cutaway_radius_mm * e.cutaway_radius_mm) w = 0;
    }
    return w;
}

double EmphasisField::weight(const Position3& origin, std::int64_t side) const {
    const Emphasis& e = emphasis;
    if (!e.any()) return 1.0;
    Vec3 g{};
    for (int i = 0; i < 3; ++i) g[i] = double(origin[i]) + 0.5 * double(side) - fovea[i];
    Vec3 w{};
    for (int r = 0; r < 3; ++r)
        w[r] = linear[3 * r] * g[0] + linear[3 * r + 1] * g[1] + linear[3 * r + 2] * g[2];
    const double d2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    const double along = w[0] * direction[0] + w[1] * direction[1] + w[2] * direction[2];
    const double across2 = std::max(0.0, d2 - along * along);
    double weight = 1.0;
    if (e.enabled) weight *= 1.0 + (e.gain - 1.0) * std::exp(-d2 / (2 * e.radius_mm * e.radius_mm));
    if ((e.translucent || e.cutaway) && along < 0) {
        if (e.translucent) weight *= e.occluder_factor;
        if (e.cutaway && across2 < e.cutaway_radius_mm * e.cutaway_radius_mm) weight = 0;
    }
    return weight;
}

void variable_box_blur(common::LargeVector<float>& rgb, std::int64_t R, std::int64_t U,
                       const std::vector<std::int32_t>& half_width) {
    // A box blur whose half-width follows the finest super-voxel behind each column
    // (thesis §2.2.4), through a summed-area table: O(1) a column whatever the radius.
    const common::LargeVector<float>& composite = rgb;
    std::vector<double> sat(static_cast<std::size_t>(3 * (R + 1) * (U + 1)), 0.0);
    auto at = [&](std::int64_t r, std::int64_t u) { return 3 * (r + (R + 1) * u); };
    for (std::int64_t u = 0; u < U; ++u)
        for (std::int64_t r = 0; r < R; ++r)
            for (int c = 0; c < 3; ++c)
                sat[at(r + 1, u + 1) + c] = composite[3 * (r + R * u) + c] + sat[at(r, u + 1) + c] +
                                            sat[at(r + 1, u) + c] - sat[at(r, u) + c];
    for (std::int64_t u = 0; u < U; ++u) {
        for (std::int64_t r = 0; r < R; ++r) {
            const std::int64_t h = half_width[static_cast<std::size_t>(r + R * u)];
            if (h <= 0) continue;
            const std::int64_t r0 = std::max<std::int64_t>(0, r - h), r1 = std::min(R, r + h + 1);
            const std::int64_t u0 = std::max<std::int64_t>(0, u - h), u1 = std::min(U, u + h + 1);
            const double area = double((r1 - r0) * (u1 - u0));
            for (int c = 0; c < 3; ++c) {
                rgb[3 * (r + R * u) + c] = float((sat[at(r1, u1) + c] - sat[at(r0, u1) + c] -
                                                  sat[at(r1, u0) + c] + sat[at(r0, u0) + c]) /
                                                 area);
            }
        }
    }
}

common::LargeVector<float> composite_columns(const ColumnImage& columns,
                                             const RenderSettings& settings) {
    common::LargeVector<float> composite;
    composite_columns(columns, settings, composite);
    return composite;
}

void composite_columns(const ColumnImage& columns, const RenderSettings& settings,
                       common::LargeVector<float>& composite) {
    const std::int64_t R = columns.right, U = columns.up;
    // Pixel = C_near + T_near · (C_far + T_far · background).
    composite.resize(static_cast<std::size_t>(3 * R * U));
    for (std::size_t i = 0; i < columns.near.size(); ++i) {
        const auto& n = columns.near[i];
        const auto& f = columns.far[i];
        composite[3 * i + 0] = float(n.r + n.t * (f.r + f.t * settings.background[0]));
        composite[3 * i + 1] = float(n.g + n.t * (f.g + f.t * settings.background[1]));
        composite[3 * i + 2] = float(n.b + n.t * (f.b + f.t * settings.background[2]));
    }
    if (settings.post_filter) {
        std::vector<std::int32_t> half(columns.finest.size());
        for (std::size_t i = 0; i < half.size(); ++i) half[i] = columns.finest[i] / 2;
        variable_box_blur(composite, R, U, half);
    }
}

Image finish_image(const ColumnImage& columns, const ViewGeometry& geometry,
                   const RenderSettings& settings) {
    return sample_composite(composite_columns(columns, settings), columns.right, geometry);
}

Image sample_composite(const common::LargeVector<float>& composite, std::int64_t right,
                       const ViewGeometry& geometry) {
    const std::int64_t R = right;
    Image image(geometry.width(), geometry.height());
    for (int y = 0; y < image.height; ++y) {
        for (int x = 0; x < image.width; ++x) {
            const auto [ir, iu] = geometry.column_of_pixel(x, y);
            const float* src = composite.data() + 3 * (ir + R * iu);
            float* dst = image.pixel(x, y);
            dst[0] = src[0];
            dst[1] = src[1];
            dst[2] = src[2];
        }
    }
    return image;
}

}  // namespace fovea::client
