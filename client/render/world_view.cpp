#include "client/render/world_view.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/util/errors.hpp"

namespace fovea::client {

using namespace fovea::common;

namespace {

constexpr double deg = std::numbers::pi / 180.0;

Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
Vec3 scaled(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }

// Up for a direction before roll: the part of +z perpendicular to d, or +y at the poles.
Vec3 default_up(const Vec3& d) {
    Vec3 up{-d[2] * d[0], -d[2] * d[1], 1 - d[2] * d[2]};
    const double n = norm(up);
    if (n < 1e-9) return {0, 1, 0};
    return scaled(up, 1 / n);
}

WorldView named(const char* name, const Vec3& d, const Vec3& up) {
    WorldView v = view_from_vectors(d, up);
    v.name = name;
    return v;
}

double parse_angle(const std::string& item, const std::string& value) {
    try {
        std::size_t used = 0;
        const double v = std::stod(value, &used);
        if (used == value.size() && std::isfinite(v)) return v;
    } catch (const std::exception&) {
    }
    throw UsageError("--view item '" + item + "': the angle is not a number of degrees");
}

}  // namespace

WorldView view_from_angles(double az_deg, double el_deg, double roll_deg) {
    el_deg = std::clamp(el_deg, -90.0, 90.0);
    const double az = az_deg * deg, el = el_deg * deg, roll = roll_deg * deg;
    Vec3 d{std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
    if (std::abs(el_deg) == 90) d = {0, 0, el_deg > 0 ? 1.0 : -1.0};
    const Vec3 up0 = default_up(d);
    const Vec3 right0 = cross(d, up0);
    WorldView v;
    v.direction = d;
    for (int i = 0; i < 3; ++i) v.up[i] = std::cos(roll) * up0[i] + std::sin(roll) * right0[i];
    char name[96];
    std::snprintf(name, sizeof name, roll_deg == 0 ? "az=%g,el=%g" : "az=%g,el=%g,roll=%g", az_deg,
                  el_deg, roll_deg);
    v.name = name;
    v.az_deg = az_deg;
    v.el_deg = el_deg;
    v.roll_deg = roll_deg;
    return v;
}

WorldView view_from_vectors(const Vec3& direction, const Vec3& up) {
    const double nd = norm(direction);
    if (!(nd > 0) || !std::isfinite(nd)) throw UsageError("view direction must be non-zero");
    const Vec3 d = scaled(direction, 1 / nd);
    Vec3 u{up[0] - dot(up, d) * d[0], up[1] - dot(up, d) * d[1], up[2] - dot(up, d) * d[2]};
    const double nu = norm(u);
    if (!(nu > 1e-12)) throw UsageError("view up must not be parallel to the direction");
    u = scaled(u, 1 / nu);
    WorldView v;
    v.direction = d;
    v.up = u;
    v.el_deg = std::asin(std::clamp(d[2], -1.0, 1.0)) / deg;
    v.az_deg = std::abs(d[2]) > 1 - 1e-15 ? 0.0 : std::atan2(d[1], d[0]) / deg;
    const Vec3 up0 = default_up(d);
    const Vec3 right0 = cross(d, up0);
    v.roll_deg = std::atan2(dot(u, right0), dot(u, up0)) / deg;
    if (std::abs(v.roll_deg) < 1e-12) v.roll_deg = 0;
    char name[96];
    std::snprintf(name, sizeof name, "az=%.6g,el=%.6g,roll=%.6g", v.az_deg, v.el_deg, v.roll_deg);
    v.name = name;
    return v;
}

Vec3 WorldView::right() const { return cross(direction, up); }

WorldView turned(const WorldView& v, double a, double b) {
    const Vec3& d0 = v.direction;
    const Vec3& u0 = v.up;
    const Vec3 r0 = v.right();
    Vec3 d1{}, u1{};
    for (int k = 0; k < 3; ++k) d1[k] = std::cos(a) * d0[k] + std::sin(a) * r0[k];
    for (int k = 0; k < 3; ++k) {
        const double d = d1[k], u = u0[k];
        d1[k] = std::cos(b) * d - std::sin(b) * u;
        u1[k] = std::cos(b) * u + std::sin(b) * d;
    }
    WorldView out = view_from_vectors(d1, u1);
    out.zoom = v.zoom;
    out.pan_right_mm = v.pan_right_mm;
    out.pan_up_mm = v.pan_up_mm;
    return out;
}

WorldView parse_world_view(std::string_view text) {
    // Anatomical names: the eye on that side of the patient, looking in (RAS world).
    if (text == "left") return named("left", {1, 0, 0}, {0, 0, 1});
    if (text == "right") return named("right", {-1, 0, 0}, {0, 0, 1});
    if (text == "posterior") return named("posterior", {0, 1, 0}, {0, 0, 1});
    if (text == "anterior") return named("anterior", {0, -1, 0}, {0, 0, 1});
    if (text == "superior") return named("superior", {0, 0, -1}, {0, 1, 0});
    if (text == "inferior") return named("inferior", {0, 0, 1}, {0, 1, 0});
    if (text == "+x" || text == "x") return named("+x", {1, 0, 0}, {0, 0, 1});
    if (text == "-x") return named("-x", {-1, 0, 0}, {0, 0, 1});
    if (text == "+y" || text == "y") return named("+y", {0, 1, 0}, {0, 0, 1});
    if (text == "-y") return named("-y", {0, -1, 0}, {0, 0, 1});
    if (text == "+z" || text == "z") return named("+z", {0, 0, 1}, {0, 1, 0});
    if (text == "-z") return named("-z", {0, 0, -1}, {0, 1, 0});
    std::optional<double> az, el, roll;
    std::size_t start = 0;
    const std::string all(text);
    while (start <= all.size() && !all.empty()) {
        const std::size_t comma = all.find(',', start);
        const std::string item = all.substr(start, comma == all.npos ? all.npos : comma - start);
        start = comma == all.npos ? all.size() + 1 : comma + 1;
        const auto eq = item.find('=');
        const std::string key = item.substr(0, eq);
        std::optional<double>* slot = key == "az"     ? &az
                                      : key == "el"   ? &el
                                      : key == "roll" ? &roll
                                                      : nullptr;
        if (eq == item.npos || !slot || slot->has_value()) {
            throw UsageError("--view '" + all +
                             "': expected left, right, anterior, posterior, superior, inferior, "
                             "+x, -x, +y, -y, +z, -z or az=DEG,el=DEG[,roll=DEG]");
        }
        *slot = parse_angle(item, item.substr(eq + 1));
    }
    if (!az || !el) {
        throw UsageError("--view '" + all + "': az=DEG and el=DEG are both required");
    }
    if (*el < -90 || *el > 90) throw UsageError("--view '" + all + "': el must be in -90..90");
    return view_from_angles(*az, *el, roll.value_or(0));
}

Camera::Camera(const Dims3& dims, const Affine& affine, const WorldView& view, int size)
    : m_view(view), m_affine(affine) {
    const auto& m = affine.m;
    m_linear = {m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]};
    const Vec3& d = view.direction;
    const Vec3& up = view.up;
    m_right = cross(d, up);
    // Project the 8 box corners (grid 0 or n, index −½ or n − ½).
    double r_min = INFINITY, r_max = -INFINITY, u_min = INFINITY, u_max = -INFINITY;
    double d_min = INFINITY, d_max = -INFINITY;
    for (int c = 0; c < 8; ++c) {
        const Vec3 index{(c & 1 ? double(dims[0]) : 0.0) - 0.5,
                         (c & 2 ? double(dims[1]) : 0.0) - 0.5,
                         (c & 4 ? double(dims[2]) : 0.0) - 0.5};
        const Vec3 w = affine.apply(index);
        r_min = std::min(r_min, dot(w, m_right));
        r_max = std::max(r_max, dot(w, m_right));
        u_min = std::min(u_min, dot(w, up));
        u_max = std::max(u_max, dot(w, up));
        d_min = std::min(d_min, dot(w, d));
        d_max = std::max(d_max, dot(w, d));
    }
    const double extent_x = r_max - r_min, extent_y = u_max - u_min;
    double pixel = 0;
    if (size > 0) {
        pixel = std::max(extent_x, extent_y) / size;
    } else {
        pixel = INFINITY;
        for (int col = 0; col < 3; ++col) {
            pixel =
                std::min(pixel, std::hypot(m_linear[col], m_linear[3 + col], m_linear[6 + col]));
        }
    }
    // Whatever the spacing, the longer side stays within max_image_side pixels.
    pixel = std::max(pixel, std::max(extent_x, extent_y) / max_image_side);
    if (!(pixel > 0) || !std::isfinite(pixel)) throw FormatError("view: degenerate volume box");
    m_width = std::max(1, static_cast<int>(std::lround(extent_x / pixel)));
    m_height = std::max(1, static_cast<int>(std::lround(extent_y / pixel)));
    const double zoom = view.zoom > 0 && std::isfinite(view.zoom) ? view.zoom : 1.0;
    m_pixel_x = (extent_x > 0 ? extent_x / m_width : pixel) / zoom;
    m_pixel_y = (extent_y > 0 ? extent_y / m_height : pixel) / zoom;
    m_r_min = 0.5 * (r_min + r_max) + view.pan_right_mm - 0.5 * m_width * m_pixel_x;
    m_u_max = 0.5 * (u_min + u_max) + view.pan_up_mm + 0.5 * m_height * m_pixel_y;
    m_d_min = d_min;
    m_depth_mm = d_max - d_min;

    // Grid coordinates: g = A⁻¹(world) + ½ for points, A⁻¹ without translation for vectors.
    const auto to_grid_point = [&](const Vec3& w) -> Vec3 {
        const auto i = affine.apply_inverse(w);
        if (!i) throw FormatError("view: the volume's affine is singular");
        return {(*i)[0] + 0.5, (*i)[1] + 0.5, (*i)[2] + 0.5};
    };
    const Vec3 o_world{m_r_min * m_right[0] + m_u_max * up[0] + d_min * d[0],
                       m_r_min * m_right[1] + m_u_max * up[1] + d_min * d[1],
                       m_r_min * m_right[2] + m_u_max * up[2] + d_min * d[2]};
    m_origin = to_grid_point(o_world);
    const auto to_grid_vector = [&](const Vec3& v) -> Vec3 {
        const Vec3 at = to_grid_point({o_world[0] + v[0], o_world[1] + v[1], o_world[2] + v[2]});
        return {at[0] - m_origin[0], at[1] - m_origin[1], at[2] - m_origin[2]};
    };
    m_dx = to_grid_vector(scaled(m_right, m_pixel_x));
    m_dy = to_grid_vector(scaled(up, -m_pixel_y));
    m_e = to_grid_vector(d);
    // Snap near-zero components so an index-axis view is recognised exactly.
    const double len = norm(m_e);
    int nonzero = 0, axis = 0;
    for (int i = 0; i < 3; ++i) {
        if (std::abs(m_e[i]) <= 1e-12 * len) {
            m_e[i] = 0;
        } else {
            ++nonzero;
            axis = i;
        }
    }
    if (nonzero == 1) m_index_axis = IndexAxis{axis, m_e[axis] > 0 ? 1 : -1};
    for (int r = 0; r < 3; ++r) {
        m_world_direction[r] =
            m_linear[3 * r] * m_e[0] + m_linear[3 * r + 1] * m_e[1] + m_linear[3 * r + 2] * m_e[2];
    }
    m_world_direction = scaled(m_world_direction, 1 / norm(m_world_direction));
}

Vec3 Camera::project(const Vec3& grid) const {
    const Vec3 w = m_affine.apply({grid[0] - 0.5, grid[1] - 0.5, grid[2] - 0.5});
    return {(dot(w, m_right) - m_r_min) / m_pixel_x, (m_u_max - dot(w, m_view.up)) / m_pixel_y,
            dot(w, m_view.direction) - m_d_min};
}

}  // namespace fovea::client
