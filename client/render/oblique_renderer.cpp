#include "client/render/oblique_renderer.hpp"

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <memory>
#include <thread>

#include "client/render/reference_renderers.hpp"
#include "common/util/parallel.hpp"
#include "common/wavelet/wavelet_volume.hpp"

namespace fovea::client {

using namespace fovea::common;

namespace {

double elapsed_ms(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

EmphasisField emphasis_field(const RenderSettings& settings, const Camera& camera,
                             const FoveaPoint<3>& fovea) {
    return {settings.emphasis, camera.linear(), camera.ray_world_direction(), fovea};
}

// The smallest voxel side in mm: how super-voxel sides (in voxels) compare with pixels.
double voxel_mm(const Camera& camera) {
    const auto& m = camera.linear();
    double v = INFINITY;
    for (int c = 0; c < 3; ++c) v = std::min(v, std::hypot(m[c], m[3 + c], m[6 + c]));
    return v;
}

inline void composite(RaySample& s, const TfSample& ts, double sigma, double chord_mm) {
    const double alpha = 1.0 - std::exp(-sigma * chord_mm);
    s.r += s.t * ts.r * alpha;
    s.g += s.t * ts.g * alpha;
    s.b += s.t * ts.b * alpha;
    s.t *= 1.0 - alpha;
}

// The adaptive path stops a ray once less than 1/1024 of the light gets through: what it
// leaves out is below a quarter of one 8-bit step.
constexpr double adaptive_min_transmittance = 1.0 / 1024;

// What a ray needs of each cell: the transfer-function entry that shades its whole subtree,
// or `mixed` when the subtree must be walked. A subtree whose leaves are all transparent
// (σ = 0) adds nothing to any ray, and one whose leaves all use one entry adds exactly what a
// single super-voxel of its size would (the chords inside sum to the chord through it, and
// 1 − e^(−σa) + e^(−σa)(1 − e^(−σb)) = 1 − e^(−σ(a+b))), so the walk takes either as one leaf
// — VolPack skips transparent voxels by run-length coding for the same reason. Uniform
// subtrees collapse only without emphasis, whose weight belongs to each super-voxel. Derived
// per frame from the octree and the transfer function in one pass over the groups; only split
// cells keep an entry (4 bytes a node), a leaf's is its value's.
template <Coefficient C>
class ShadedCells {
  public:
    static constexpr std::uint32_t mixed = std::numeric_limits<std::uint32_t>::max();

    ShadedCells(const SuperVoxelOctree<C>& octree, const BakedTransferFunction& tf,
                bool per_leaf_weights)
        : m_octree(octree), m_tf(tf), m_split_entry(octree.cell_count() / 8) {
        // Child groups come after their parent's: downwards, every group follows its subtree.
        for (std::size_t g = m_split_entry.size(); g-- > 0;) {
            std::uint32_t kids[8];
            for (int k = 0; k < 8; ++k) kids[k] = entry(static_cast<std::uint32_t>(8 * g + k));
            bool same = kids[0] != mixed, transparent = same;
            for (int k = 0; k < 8 && transparent; ++k) {
                transparent = kids[k] != mixed && tf.at(kids[k]).sigma == 0;
            }
            for (int k = 1; k < 8 && same; ++k) same = kids[k] == kids[0];
            // A label function draws coarse leaves apart from voxels, so only transparent
            // subtrees may pass for one leaf.
            const bool merge = same && !per_leaf_weights && !tf.draws_coarse_apart();
            m_split_entry[g] = transparent || merge ? kids[0] : mixed;
        }
    }
    std::uint32_t entry(std::uint32_t c) const {
        if (const std::uint32_t first = m_octree.children(c); first != 0) {
            return m_split_entry[first >> 3];
        }
        return static_cast<std::uint32_t>(m_tf.index(double(m_octree.leaf_value(c))));
    }

  private:
    const SuperVoxelOctree<C>& m_octree;
    const BakedTransferFunction& m_tf;
    /// Per group: the entry of the cell it splits (level-0 groups: unused).
    std::vector<std::uint32_t> m_split_entry;
};

// Parametric octree traversal (after Revelles, Ureña and Lastra 2000): a ray enters each node
// it crosses once and meets the node's children in order; a child's slab parameters are its
// parent's, halved — no point location per step, no floor. Axes where the ray runs backwards
// are mirrored (children visited as index ^ flip), so every slab is entered at its t0 and left
// at its t1. `shade(entry, origin, side, chord_mm)` gets every leaf (or collapsed subtree,
// see ShadedCells) with a chord inside [lo, hi] and returns false to stop.
template <Coefficient C, class Shade>
class ParametricWalk {
  public:
    ParametricWalk(const SuperVoxelOctree<C>& octree, const ShadedCells<C>& shaded, const Vec3& g0,
                   const Vec3& e, double lo, double hi, Shade& shade)
        : m_octree(octree), m_shaded(shaded), m_g0(g0), m_e(e), m_lo(lo), m_hi(hi), m_shade(shade) {
        for (int k = 0; k < 3; ++k) {
            m_inv[k] = e[k] != 0 ? 1 / e[k] : 0;
            m_flip[k] = e[k] < 0 ? 1 : 0;
        }
    }

    // Walks the subtree of cell `c` (origin, side in voxels); false once shade said stop.
    bool walk(std::uint32_t c, const Position3& origin, std::int64_t side) {
        double t0[3], t1[3];
        for (int k = 0; k < 3; ++k) {
            const double a = (double(origin[k]) - m_g0[k]) * m_inv[k];
            const double b = (double(origin[k] + side) - m_g0[k]) * m_inv[k];
            if (m_e[k] > 0) {
                t0[k] = a;
                t1[k] = b;
            } else if (m_e[k] < 0) {
                t0[k] = b;
                t1[k] = a;
            } else {
                t0[k] = -INFINITY;
                t1[k] = INFINITY;
            }
        }
        return node(c, origin, side, t0, t1);
    }

  private:
    bool node(std::uint32_t c, const Position3& origin, std::int64_t side, const double* t0,
              const double* t1) {
        const double t_in = std::max({t0[0], t0[1], t0[2]});
        const double t_out = std::min({t1[0], t1[1], t1[2]});
        if (t_out <= m_lo || t_in >= m_hi || t_out <= t_in) return true;
        const std::uint32_t entry = m_shaded.entry(c);
        if (entry != ShadedCells<C>::mixed) {
            return m_shade(entry, origin, side, std::min(t_out, m_hi) - std::max(t_in, m_lo));
        }
        const std::uint32_t children = m_octree.children(c);
        const std::int64_t h = side / 2;
        double tm[3];
        for (int k = 0; k < 3; ++k) {
            tm[k] = m_e[k] != 0 ? 0.5 * (t0[k] + t1[k])
                                : (m_g0[k] < double(origin[k] + h) ? INFINITY : -INFINITY);
        }
        // The first child: the upper half of every axis whose midplane lies before entry.
        int bits = 0;
        for (int k = 0; k < 3; ++k) {
            if (tm[k] < t_in) bits |= 1 << k;
        }
        while (true) {
            double c0[3], c1[3];
            Position3 o = origin;
            int child = 0;
            for (int k = 0; k < 3; ++k) {
                const int upper = (bits >> k) & 1;
                c0[k] = upper ? tm[k] : t0[k];
                c1[k] = upper ? t1[k] : tm[k];
                const int actual = upper ^ m_flip[k];
                child |= actual << k;
                o[k] += actual * h;
            }
            if (!node(children + std::uint32_t(child), o, h, c0, c1)) return false;
            // Leave the child through its nearest exit plane: into the upper half of that axis,
            // or out of this node when the child already was the upper half.
            int exit_axis = 0;
            if (c1[1] < c1[exit_axis]) exit_axis = 1;
            if (c1[2] < c1[exit_axis]) exit_axis = 2;
            if ((bits >> exit_axis) & 1) return true;
            bits |= 1 << exit_axis;
        }
    }

    const SuperVoxelOctree<C>& m_octree;
    const ShadedCells<C>& m_shaded;
    Vec3 m_g0, m_e, m_inv{};
    int m_flip[3]{};
    double m_lo, m_hi;
    Shade& m_shade;
};

// One exact ray through the octree leaves at pixel-space point (x, y): the level-0 cells by a
// DDA over their grid, the leaves inside each by the parametric walk. `min_transmittance` > 0
// ends the ray once less light than that gets through (the adaptive path); 0 is exact.
template <Coefficient C>
RaySample trace_leaf_ray(const SuperVoxelOctree<C>& octree, const ShadedCells<C>& shaded,
                         const BakedTransferFunction& tf, const EmphasisField& field,
                         const Camera& camera, double x, double y, double min_transmittance = 0) {
    RaySample s;
    const Vec3 g0 = camera.ray_origin(x, y);
    const Vec3& e = camera.ray_direction();
    const auto& layout = octree.header().layout;
    const Dims3& dims = layout.dims();
    double t0 = 0, t1 = 0;
    if (!clip_ray_to_box(g0, e, camera.depth_mm(), dims, t0, t1)) return s;
    const bool weighted = field.emphasis.any();
    auto shade = [&](std::uint32_t entry, const Position3& origin, std::int64_t side,
                     double chord_mm) {
        const TfSample& ts = tf.at(tf.entry_at_side(entry, side));
        if (ts.sigma != 0) {
            composite(s, ts, weighted ? ts.sigma * field.weight(origin, side) : ts.sigma,
                      chord_mm);
        }
        s.finest = std::min(s.finest, side);
        ++s.steps;
        return s.t >= min_transmittance;
    };
    ParametricWalk<C, decltype(shade)> leaves(octree, shaded, g0, e, t0, t1, shade);
    // The level-0 cells in ray order (Amanatides and Woo): step across whichever face comes
    // next; each cell's chord is the walk's own business, so a cell met only at an edge just
    // adds nothing.
    const std::int64_t side0 = layout.block_side(0);
    const Dims3 n0 = layout.approximation_dims();
    std::int64_t cell[3], last[3];
    double inv[3];
    for (int k = 0; k < 3; ++k) {
        last[k] = (dims[k] - 1) / side0;
        const double at = (g0[k] + t0 * e[k]) / double(side0);
        // On a face, a ray going down belongs to the cell below it.
        const auto i = static_cast<std::int64_t>(e[k] >= 0 ? std::floor(at) : std::ceil(at) - 1);
        cell[k] = std::clamp<std::int64_t>(i, 0, last[k]);
        inv[k] = e[k] != 0 ? 1 / e[k] : 0;
    }
    while (true) {
        const auto c = static_cast<std::uint32_t>(cell[0] + n0[0] * (cell[1] + n0[1] * cell[2]));
        if (!leaves.walk(c, {cell[0] * side0, cell[1] * side0, cell[2] * side0}, side0)) break;
        int axis = -1;
        double t_next = t1;
        for (int k = 0; k < 3; ++k) {
            if (e[k] == 0) continue;
            const double face = double((cell[k] + (e[k] > 0 ? 1 : 0)) * side0);
            const double tk = (face - g0[k]) * inv[k];
            if (tk < t_next) {
                t_next = tk;
                axis = k;
            }
        }
        if (axis < 0) break;
        cell[axis] += e[axis] > 0 ? 1 : -1;
        if (cell[axis] < 0 || cell[axis] > last[axis]) break;
    }
    return s;
}

// `finest` is the side in voxels of the finest super-voxel behind the pixel, or `missed` for a
// ray that missed the volume (nothing to blur, nothing that limits a tile).
struct Pixel {
    static constexpr std::int32_t missed = std::numeric_limits<std::int32_t>::max();
    float rgb[3] = {0, 0, 0};
    std::int32_t finest = 1;
};

Pixel to_pixel(const RaySample& s, const RenderSettings& settings) {
    Pixel p;
    p.rgb[0] = float(s.r + s.t * settings.background[0]);
    p.rgb[1] = float(s.g + s.t * settings.background[1]);
    p.rgb[2] = float(s.b + s.t * settings.background[2]);
    p.finest = s.steps == 0 ? Pixel::missed
                            : static_cast<std::int32_t>(std::min<std::int64_t>(s.finest, 1 << 30));
    return p;
}

// The post filter in image space: the half-width follows the projected side of the finest
// super-voxel behind each pixel (`finest`, per pixel; Pixel::missed for none).
void post_filter(Image& image, const std::vector<std::int32_t>& finest, const Camera& camera) {
    const double px_per_voxel =
        voxel_mm(camera) / std::min(camera.pixel_mm_x(), camera.pixel_mm_y());
    std::vector<std::int32_t> half(finest.size());
    for (std::size_t i = 0; i < finest.size(); ++i) {
        half[i] = static_cast<std::int32_t>(
            finest[i] == Pixel::missed
                ? 0.0
                : std::min(1e6, std::floor(0.5 * double(finest[i]) * px_per_voxel)));
    }
    variable_box_blur(image.rgb, image.width, image.height, half);
}

// The image from per-pixel results, post-filtered when asked.
Image finish_pixels(const std::vector<Pixel>& pixels, const Camera& camera,
                    const RenderSettings& settings) {
    Image image(camera.width(), camera.height());
    std::vector<std::int32_t> finest(settings.post_filter ? pixels.size() : 0);
    for (std::size_t i = 0; i < pixels.size(); ++i) {
        for (int c = 0; c < 3; ++c) image.rgb[3 * i + c] = pixels[i].rgb[c];
        if (!finest.empty()) finest[i] = pixels[i].finest;
    }
    if (settings.post_filter) post_filter(image, finest, camera);
    return image;
}

// The image of a renderer that traced every pixel, and its counters.
Image finish_per_pixel(const std::vector<Pixel>& pixels, const Camera& camera,
                       const RenderSettings& settings, std::uint64_t visits,
                       std::chrono::steady_clock::time_point t0, RenderStats* stats) {
    Image image = finish_pixels(pixels, camera, settings);
    if (stats) {
        *stats = {};
        stats->visits = visits;
        stats->rays = static_cast<std::uint64_t>(camera.width()) * camera.height();
        stats->oblique = !camera.index_axis();
        stats->render_ms = elapsed_ms(t0);
    }
    return image;
}

}  // namespace

bool clip_ray_to_box(const Vec3& g0, const Vec3& e, double t_max, const Dims3& dims,
                     double& t_enter, double& t_exit) {
    t_enter = 0;
    t_exit = t_max;
    for (int k = 0; k < 3; ++k) {
        if (e[k] == 0) {
            if (!(g0[k] >= 0 && g0[k] < double(dims[k]))) return false;  // voxels are [i, i+1)
            continue;
        }
        double a = (0 - g0[k]) / e[k], b = (double(dims[k]) - g0[k]) / e[k];
        if (a > b) std::swap(a, b);
        t_enter = std::max(t_enter, a);
        t_exit = std::min(t_exit, b);
    }
    return t_enter < t_exit;
}

template <Coefficient C>
Image render_exact(const SuperVoxelOctree<C>& octree, const BakedTransferFunction& tf,
                   const RenderSettings& settings, const Camera& camera, const FoveaPoint<3>& fovea,
                   RenderStats* stats) {
    const auto t0 = std::chrono::steady_clock::now();
    const EmphasisField field = emphasis_field(settings, camera, fovea);
    const ShadedCells<C> shaded(octree, tf, settings.emphasis.any());
    const int W = camera.width(), H = camera.height();
    std::vector<Pixel> pixels(static_cast<std::size_t>(W) * H);
    std::atomic<std::uint64_t> visits{0};
    // Rows one at a time: the costly rows are the few through the fovea.
    const int workers =
        std::min(H, settings.threads > 0 ? settings.threads : default_thread_count());
    std::atomic<int> next_row{0};
    parallel_for(
        0, workers,
        [&](std::int64_t, std::int64_t) {
            std::uint64_t local = 0;
            for (int r = next_row++; r < H; r = next_row++) {
                for (int c = 0; c < W; ++c) {
                    const RaySample s =
                        trace_leaf_ray(octree, shaded, tf, field, camera, c + 0.5 + pixel_tie_nudge,
                                       r + 0.5 + pixel_tie_nudge);
                    pixels[static_cast<std::size_t>(r) * W + c] = to_pixel(s, settings);
                    local += s.steps;
                }
            }
            visits += local;
        },
        workers);
    return finish_per_pixel(pixels, camera, settings, visits, t0, stats);
}

namespace {

// The rays on the tiles' edges, shared by neighbouring tiles: such a ray is traced once, by
// whichever tile needs it first (the other waits for it if it is in flight). Only the lattice
// lines x ≡ 0 or y ≡ 0 (mod w0) are kept; a tile's inner points are its own.
class EdgeRays {
  public:
    EdgeRays(int columns, int rows, int w0)
        : m_rows(rows),
          m_columns(columns),
          m_w0(w0),
          m_vertical(static_cast<std::size_t>((columns - 1) / w0 + 1) * rows),
          m_points(m_vertical + static_cast<std::size_t>((rows - 1) / w0 + 1) * columns),
          m_state(new std::atomic<std::uint8_t>[m_points.size()]()) {}

    static bool on_edge(int x, int y, int w0) { return x % w0 == 0 || y % w0 == 0; }

    // The ray at edge point (x, y), tracing it with `trace()` when nobody has yet; true in
    // `traced_here` when this call traced it.
    template <class Trace>
    const Pixel& get(int x, int y, Trace&& trace, bool& traced_here) {
        const std::size_t i = x % m_w0 == 0
                                  ? static_cast<std::size_t>(x / m_w0) * m_rows + y
                                  : m_vertical + static_cast<std::size_t>(y / m_w0) * m_columns + x;
        traced_here = false;
        std::uint8_t state = m_state[i].load(std::memory_order_acquire);
        if (state == done) return m_points[i];
        std::uint8_t expected = none;
        if (m_state[i].compare_exchange_strong(expected, busy, std::memory_order_acq_rel)) {
            m_points[i] = trace();
            m_state[i].store(done, std::memory_order_release);
            traced_here = true;
            return m_points[i];
        }
        while (m_state[i].load(std::memory_order_acquire) != done) std::this_thread::yield();
        return m_points[i];
    }

  private:
    static constexpr std::uint8_t none = 0, busy = 1, done = 2;
    int m_rows, m_columns, m_w0;
    std::size_t m_vertical;  // points on the vertical lines, stored first
    std::vector<Pixel> m_points;
    std::unique_ptr<std::atomic<std::uint8_t>[]> m_state;
};

// The volume box's outline on the image: the convex hull of its 8 projected corners, in pixel
// space, counter-clockwise.
class Outline {
  public:
    Outline(const Camera& camera, const Dims3& dims) {
        std::vector<std::array<double, 2>> p;
        for (int c = 0; c < 8; ++c) {
            const Vec3 q =
                camera.project({c & 1 ? double(dims[0]) : 0.0, c & 2 ? double(dims[1]) : 0.0,
                                c & 4 ? double(dims[2]) : 0.0});
            p.push_back({q[0], q[1]});
        }
        std::sort(p.begin(), p.end());
        // Andrew's monotone chain.
        const auto cross = [](const auto& o, const auto& a, const auto& b) {
            return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
        };
        std::vector<std::array<double, 2>> hull(2 * p.size());
        std::size_t k = 0;
        for (std::size_t i = 0; i < p.size(); ++i) {
            while (k >= 2 && cross(hull[k - 2], hull[k - 1], p[i]) <= 0) --k;
            hull[k++] = p[i];
        }
        for (std::size_t i = p.size() - 1, t = k + 1; i-- > 0;) {
            while (k >= t && cross(hull[k - 2], hull[k - 1], p[i]) <= 0) --k;
            hull[k++] = p[i];
        }
        hull.resize(k > 1 ? k - 1 : k);
        m_hull = std::move(hull);
    }

    // Whether the hull meets the rectangle of pixel centres of the tile with top-left lattice
    // pixel (x, y) and side w (separating axes: the rectangle's two, the hull's edges).
    bool meets(int x, int y, int w) const {
        const double x0 = x + 0.5, x1 = x + w + 0.5, y0 = y + 0.5, y1 = y + w + 0.5;
        double min_x = INFINITY, max_x = -INFINITY, min_y = INFINITY, max_y = -INFINITY;
        for (const auto& q : m_hull) {
            min_x = std::min(min_x, q[0]);
            max_x = std::max(max_x, q[0]);
            min_y = std::min(min_y, q[1]);
            max_y = std::max(max_y, q[1]);
        }
        if (max_x < x0 || min_x > x1 || max_y < y0 || min_y > y1) return false;
        const std::size_t n = m_hull.size();
        for (std::size_t i = 0; i < n && n >= 3; ++i) {
            const auto& a = m_hull[i];
            const auto& b = m_hull[(i + 1) % n];
            // The hull lies left of a→b; the rectangle is cut off if it lies wholly right.
            const auto side = [&](double px, double py) {
                return (b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0]);
            };
            if (std::max({side(x0, y0), side(x1, y0), side(x0, y1), side(x1, y1)}) < 0) {
                return false;
            }
        }
        return true;
    }

  private:
    std::vector<std::array<double, 2>> m_hull;
};

// One tile of the adaptive lattice: a (w0 + 1)² grid of points, traced or interpolated.
template <Coefficient C>
class TileRefiner {
  public:
    TileRefiner(const SuperVoxelOctree<C>& octree, const ShadedCells<C>& shaded,
                const BakedTransferFunction& tf, const EmphasisField& field, const Camera& camera,
                const RenderSettings& settings, int w0, double px_per_voxel, EdgeRays& traced,
                const Outline& outline)
        : m_traced(traced),
          m_outline(outline),
          m_octree(octree),
          m_shaded(shaded),
          m_tf(tf),
          m_field(field),
          m_camera(camera),
          m_settings(settings),
          m_w0(w0),
          m_px_per_voxel(px_per_voxel),
          m_fovea_px(camera.project({field.fovea[0], field.fovea[1], field.fovea[2]})),
          m_points(static_cast<std::size_t>(w0 + 1) * (w0 + 1)),
          m_state(m_points.size()) {}

    // Fills the tile whose top-left lattice point is pixel (x0, y0): its colours into `image`,
    // and the finest super-voxel side behind each pixel into `finest` unless that is empty.
    void fill(int x0, int y0, Image& image, std::vector<std::int32_t>& finest) {
        std::fill(m_state.begin(), m_state.end(), State::none);
        m_x0 = x0;
        m_y0 = y0;
        trace(0, 0);
        trace(m_w0, 0);
        trace(0, m_w0);
        trace(m_w0, m_w0);
        refine(0, 0, m_w0);
        // Write the pixels this tile owns: [x0, x0 + w0) × [y0, y0 + w0) within the image.
        const int W = m_camera.width(), H = m_camera.height();
        for (int j = 0; j < m_w0 && y0 + j < H; ++j) {
            for (int i = 0; i < m_w0 && x0 + i < W; ++i) {
                const Pixel& p = point(i, j);
                const std::size_t at = static_cast<std::size_t>(y0 + j) * W + (x0 + i);
                for (int c = 0; c < 3; ++c) image.rgb[3 * at + c] = p.rgb[c];
                if (!finest.empty()) finest[at] = p.finest;
                if (state(i, j) == State::interpolated) ++warp_pixels;
            }
        }
    }

    std::uint64_t visits = 0, rays = 0, splits = 0, warp_pixels = 0;

  private:
    enum class State : std::uint8_t { none, interpolated, traced };

    std::size_t at(int i, int j) const { return static_cast<std::size_t>(j) * (m_w0 + 1) + i; }
    Pixel& point(int i, int j) { return m_points[at(i, j)]; }
    State state(int i, int j) const { return m_state[at(i, j)]; }
    void set(int i, int j, const Pixel& p, State s) {
        m_points[at(i, j)] = p;
        m_state[at(i, j)] = s;
    }
    void trace(int i, int j) {
        if (state(i, j) == State::traced) return;
        const auto trace_here = [&] {
            const RaySample s = trace_leaf_ray(
                m_octree, m_shaded, m_tf, m_field, m_camera, m_x0 + i + 0.5 + pixel_tie_nudge,
                m_y0 + j + 0.5 + pixel_tie_nudge, adaptive_min_transmittance);
            visits += s.steps;
            ++rays;
            return to_pixel(s, m_settings);
        };
        if (!EdgeRays::on_edge(i, j, m_w0)) {
            set(i, j, trace_here(), State::traced);
            return;
        }
        bool traced_here = false;
        set(i, j, m_traced.get(m_x0 + i, m_y0 + j, trace_here, traced_here), State::traced);
    }

    // Foveated accuracy: tiles that reach into the disc round the fovea's projection get an
    // eighth of the periphery's tolerance.
    double tolerance(int i0, int j0, int w) const {
        const double x0 = m_x0 + i0, y0 = m_y0 + j0;
        const double dx = std::max({0.0, x0 - m_fovea_px[0], m_fovea_px[0] - (x0 + w)});
        const double dy = std::max({0.0, y0 - m_fovea_px[1], m_fovea_px[1] - (y0 + w)});
        const double r = m_settings.oblique_fovea_radius_px;
        return m_settings.oblique_tolerance * (dx * dx + dy * dy <= r * r ? 0.125 : 1.0);
    }

    void refine(int i0, int j0, int w) {
        if (w <= 1) return;
        const Pixel& a = point(i0, j0);
        const Pixel& b = point(i0 + w, j0);
        const Pixel& c = point(i0, j0 + w);
        const Pixel& d = point(i0 + w, j0 + w);
        const std::int32_t finest = std::min({a.finest, b.finest, c.finest, d.finest});
        // Smooth enough to interpolate: no corner ray met a super-voxel smaller than the
        // tile, and either the corners agree or the traced centre lies where the bilinear
        // patch puts it (a gradient is fine, a bump is not). A tile whose corners all miss the
        // volume is background only if the volume's outline stays out of it.
        const double tol = tolerance(i0, j0, w);
        bool smooth = finest == Pixel::missed ? !m_outline.meets(m_x0 + i0, m_y0 + j0, w)
                                              : double(w) <= double(finest) * m_px_per_voxel;
        bool flat = smooth;
        for (int k = 0; k < 3 && flat; ++k) {
            const float lo = std::min({a.rgb[k], b.rgb[k], c.rgb[k], d.rgb[k]});
            const float hi = std::max({a.rgb[k], b.rgb[k], c.rgb[k], d.rgb[k]});
            flat = double(hi - lo) <= tol;
        }
        const int h = w / 2;
        // The volume's silhouette runs through a tile whose corners partly miss it: no
        // interpolating across it unless the colours agree anyway; a tolerance of 0 means
        // only between rays that agree.
        const int missed = (a.finest == Pixel::missed) + (b.finest == Pixel::missed) +
                           (c.finest == Pixel::missed) + (d.finest == Pixel::missed);
        if (smooth && !flat && (tol == 0 || (missed > 0 && missed < 4))) smooth = false;
        if (smooth && !flat) {
            trace(i0 + h, j0 + h);
            const Pixel& m = point(i0 + h, j0 + h);
            for (int k = 0; k < 3 && smooth; ++k) {
                const double mean = 0.25 * (double(a.rgb[k]) + b.rgb[k] + c.rgb[k] + d.rgb[k]);
                smooth = std::abs(double(m.rgb[k]) - mean) <= tol &&
                         std::min(m.finest, finest) == finest;
            }
        }
        if (smooth) {
            const Pixel pa = a, pb = b, pc = c, pd = d;
            const float inv = 1.0f / float(w);
            for (int j = 0; j <= w; ++j) {
                for (int i = 0; i <= w; ++i) {
                    if (state(i0 + i, j0 + j) != State::none) continue;
                    const float u = float(i) * inv, v = float(j) * inv;
                    Pixel p;
                    for (int k = 0; k < 3; ++k) {
                        p.rgb[k] = (1 - v) * ((1 - u) * pa.rgb[k] + u * pb.rgb[k]) +
                                   v * ((1 - u) * pc.rgb[k] + u * pd.rgb[k]);
                    }
                    p.finest = finest;
                    set(i0 + i, j0 + j, p, State::interpolated);
                }
            }
            return;
        }
        ++splits;
        trace(i0 + h, j0);
        trace(i0, j0 + h);
        trace(i0 + h, j0 + h);
        trace(i0 + w, j0 + h);
        trace(i0 + h, j0 + w);
        refine(i0, j0, h);
        refine(i0 + h, j0, h);
        refine(i0, j0 + h, h);
        refine(i0 + h, j0 + h, h);
    }

    EdgeRays& m_traced;
    const Outline& m_outline;
    const SuperVoxelOctree<C>& m_octree;
    const ShadedCells<C>& m_shaded;
    const BakedTransferFunction& m_tf;
    const EmphasisField& m_field;
    const Camera& m_camera;
    const RenderSettings& m_settings;
    int m_w0;
    double m_px_per_voxel;
    common::Vec3 m_fovea_px;  // the fovea's projection, pixel space
    int m_x0 = 0, m_y0 = 0;
    std::vector<Pixel> m_points;
    std::vector<State> m_state;
};

}  // namespace

template <Coefficient C>
Image render_adaptive(const SuperVoxelOctree<C>& octree, const BakedTransferFunction& tf,
                      const RenderSettings& settings, const Camera& camera,
                      const FoveaPoint<3>& fovea, RenderStats* stats, Image* reuse) {
    const auto t0 = std::chrono::steady_clock::now();
    const EmphasisField field = emphasis_field(settings, camera, fovea);
    const int W = camera.width(), H = camera.height();
    const double px_per_voxel =
        voxel_mm(camera) / std::max(camera.pixel_mm_x(), camera.pixel_mm_y());
    // The first lattice: one point per level-0 super-voxel side (a power of two, ≤ 64 px).
    const double side0_px = double(octree.header().layout.block_side(0)) * px_per_voxel;
    int w0 = 1;
    while (w0 * 2 <= std::min(64.0, side0_px)) w0 *= 2;
    const int tiles_x = (W + w0 - 1) / w0;
    const int tiles_y = (H + w0 - 1) / w0;
    EdgeRays traced(tiles_x * w0 + 1, tiles_y * w0 + 1, w0);
    const Outline outline(camera, octree.header().layout.dims());
    const ShadedCells<C> shaded(octree, tf, settings.emphasis.any());
    Image image;
    if (reuse != nullptr) image = std::move(*reuse);
    image.reset(W, H);
    std::vector<std::int32_t> finest(settings.post_filter ? static_cast<std::size_t>(W) * H : 0);
    std::atomic<std::uint64_t> visits{0}, rays{0}, splits{0}, warp{0};
    // Tiles own disjoint pixels, so they run in parallel without sharing writes; the rays on
    // their shared edges are traced once through `traced`. The work is all round the fovea's
    // projection, so workers take tiles one at a time rather than fixed slabs; the picture does
    // not depend on who took which.
    const int tiles = tiles_x * tiles_y;
    const int workers =
        std::min(tiles, settings.threads > 0 ? settings.threads : default_thread_count());
    std::atomic<int> next_tile{0};
    parallel_for(
        0, workers,
        [&](std::int64_t, std::int64_t) {
            TileRefiner<C> refiner(octree, shaded, tf, field, camera, settings, w0, px_per_voxel,
                                   traced, outline);
            for (int t = next_tile++; t < tiles; t = next_tile++) {
                refiner.fill((t % tiles_x) * w0, (t / tiles_x) * w0, image, finest);
            }
            visits += refiner.visits;
            rays += refiner.rays;
            splits += refiner.splits;
            warp += refiner.warp_pixels;
        },
        workers);
    if (settings.post_filter) post_filter(image, finest, camera);
    if (stats) {
        *stats = {};
        stats->visits = visits;
        stats->rays = rays;
        stats->splits = splits;
        stats->warp_pixels = warp;
        stats->oblique = !camera.index_axis();
        stats->render_ms = elapsed_ms(t0);
    }
    return image;
}

template <Coefficient C>
Image render_straightforward_world(const WaveletHeader& header, std::span<const C> approximation,
                                   const NodeSet<C>& nodes, const SuperVoxelOctree<C>& octree,
                                   const BakedTransferFunction& tf, const RenderSettings& settings,
                                   const Camera& camera, const FoveaPoint<3>& fovea,
                                   RenderStats* stats) {
    const auto t0 = std::chrono::steady_clock::now();
    const Volume full = reconstruct_volume<C>(header, approximation, nodes, settings.threads);
    const Dims3& d = header.layout.dims();
    const EmphasisField field = emphasis_field(settings, camera, fovea);
    // The emphasis weight belongs to a super-voxel: paint each leaf's weight into its voxels.
    std::vector<double> weight;  // double: the reference keeps the renderers' precision
    if (settings.emphasis.any()) {
        weight.assign(static_cast<std::size_t>(full.voxel_count()), 1.0);
        octree.for_each_leaf([&](int, const Position3& o, std::int64_t s, C) {
            const double w = field.weight(o, s);
            for (std::int64_t z = o[2]; z < std::min(o[2] + s, d[2]); ++z)
                for (std::int64_t y = o[1]; y < std::min(o[1] + s, d[1]); ++y)
                    for (std::int64_t x = o[0]; x < std::min(o[0] + s, d[0]); ++x)
                        weight[full.index(x, y, z)] = w;
        });
    }
    const std::vector<std::uint8_t> coarse = coarse_voxels(octree, tf, d);
    const int W = camera.width(), H = camera.height();
    std::vector<Pixel> pixels(static_cast<std::size_t>(W) * H);
    std::atomic<std::uint64_t> visits{0};
    const Vec3& e = camera.ray_direction();
    parallel_for(
        0, H,
        [&](std::int64_t r0, std::int64_t r1) {
            std::uint64_t local = 0;
            visit_samples(full, [&](const auto& samples) {
                for (std::int64_t r = r0; r < r1; ++r) {
                    for (int c = 0; c < W; ++c) {
                        RaySample s;
                        const Vec3 g0 =
                            camera.ray_origin(c + 0.5 + pixel_tie_nudge, r + 0.5 + pixel_tie_nudge);
                        double ta = 0, tb = 0;
                        if (clip_ray_to_box(g0, e, camera.depth_mm(), d, ta, tb)) {
                            std::size_t i = 0;
                            walk_cells(
                                g0, e, ta, tb, d,
                                [&](const Position3& p) {
                                    i = static_cast<std::size_t>(full.index(p[0], p[1], p[2]));
                                    return std::pair<Position3, std::int64_t>{p, 1};
                                },
                                [&](const Position3&, std::int64_t, double chord_mm) {
                                    const TfSample& ts = tf.lookup(
                                        double(samples[i]), !coarse.empty() && coarse[i] ? 2 : 1);
                                    const double w = weight.empty() ? 1.0 : weight[i];
                                    composite(s, ts, ts.sigma * w, chord_mm);
                                    ++s.steps;
                                });
                        }
                        s.finest = 1;
                        pixels[static_cast<std::size_t>(r * W + c)] = to_pixel(s, settings);
                        local += s.steps;
                    }
                }
            });
            visits += local;
        },
        settings.threads);
    return finish_per_pixel(pixels, camera, settings, visits, t0, stats);
}

#define FOVEA_OBLIQUE_INSTANTIATE(C)                                                              \
    template Image render_exact(const SuperVoxelOctree<C>&, const BakedTransferFunction&,         \
                                const RenderSettings&, const Camera&, const FoveaPoint<3>&,       \
                                RenderStats*);                                                    \
    template Image render_adaptive(const SuperVoxelOctree<C>&, const BakedTransferFunction&,      \
                                   const RenderSettings&, const Camera&, const FoveaPoint<3>&,    \
                                   RenderStats*, Image*);                                         \
    template Image render_straightforward_world(                                                  \
        const WaveletHeader&, std::span<const C>, const NodeSet<C>&, const SuperVoxelOctree<C>&,  \
        const BakedTransferFunction&, const RenderSettings&, const Camera&, const FoveaPoint<3>&, \
        RenderStats*);
FOVEA_OBLIQUE_INSTANTIATE(std::int32_t)
FOVEA_OBLIQUE_INSTANTIATE(float)
#undef FOVEA_OBLIQUE_INSTANTIATE

}  // namespace fovea::client
