#include "common/wavelet/s_transform.hpp"

#include "common/util/errors.hpp"
#include "common/util/parallel.hpp"

namespace fovea::common {
namespace {

// Lifts `count` pairs (a[i·stride], b[i·stride]). The stride-1 case gets its own loop so the
// compiler vectorises it: the finest step, where nearly all the work is, has stride 1.
template <Coefficient C, bool Forward>
inline void lift_rows(C* a, C* b, std::int64_t count, std::int64_t stride) {
    if (stride == 1) {
        for (std::int64_t i = 0; i < count; ++i) {
            if constexpr (Forward)
                lift_forward(a[i], b[i]);
            else
                lift_inverse(a[i], b[i]);
        }
    } else {
        for (std::int64_t i = 0; i < count * stride; i += stride) {
            if constexpr (Forward)
                lift_forward(a[i], b[i]);
            else
                lift_inverse(a[i], b[i]);
        }
    }
}

// One step's three axis passes at sample stride h. Forward runs x, y, z; inverse z, y, x.
template <Coefficient C, bool Forward>
void transform_step(C* grid, const Dims3& p, std::int64_t h, int threads) {
    const std::int64_t nx = p[0], ny = p[1], nz = p[2];
    const std::int64_t row = nx, plane = nx * ny;
    const std::int64_t samples_x = nx / h;  // samples per row at this step

    auto pass_x = [&] {
        parallel_for(
            0, nz / h,
            [&](std::int64_t z0, std::int64_t z1) {
                for (std::int64_t zi = z0; zi < z1; ++zi) {
                    for (std::int64_t y = 0; y < ny; y += h) {
                        C* r = grid + zi * h * plane + y * row;
                        // Pairs are (2k·h, (2k+1)·h): a de-interleave, so a plain pair loop.
                        for (std::int64_t k = 0; k < samples_x / 2; ++k) {
                            if constexpr (Forward) {
                                lift_forward(r[2 * k * h], r[(2 * k + 1) * h]);
                            } else {
                                lift_inverse(r[2 * k * h], r[(2 * k + 1) * h]);
                            }
                        }
                    }
                }
            },
            threads);
    };
    auto pass_y = [&] {
        parallel_for(
            0, nz / h,
            [&](std::int64_t z0, std::int64_t z1) {
                for (std::int64_t zi = z0; zi < z1; ++zi) {
                    C* pl = grid + zi * h * plane;
                    for (std::int64_t y = 0; y < ny; y += 2 * h) {
                        lift_rows<C, Forward>(pl + y * row, pl + (y + h) * row, samples_x, h);
                    }
                }
            },
            threads);
    };
    auto pass_z = [&] {
        parallel_for(
            0, ny / h,
            [&](std::int64_t y0, std::int64_t y1) {
                for (std::int64_t yi = y0; yi < y1; ++yi) {
                    C* r = grid + yi * h * row;
                    for (std::int64_t z = 0; z < nz; z += 2 * h) {
                        lift_rows<C, Forward>(r + z * plane, r + (z + h) * plane, samples_x, h);
                    }
                }
            },
            threads);
    };
    if constexpr (Forward) {
        pass_x();
        pass_y();
        pass_z();
    } else {
        pass_z();
        pass_y();
        pass_x();
    }
}

void check_grid(std::size_t size, const Dims3& p, int levels) {
    FOVEA_CHECK(levels >= 0 && levels < 63);
    FOVEA_CHECK(static_cast<std::int64_t>(size) == voxel_count(p));
    for (std::int64_t side : p) FOVEA_CHECK(side > 0 && side % (std::int64_t{1} << levels) == 0);
}

}  // namespace

template <Coefficient C>
void forward_s_transform(std::span<C> grid, const Dims3& padded, int levels, int threads) {
    check_grid(grid.size(), padded, levels);
    for (int j = 1; j <= levels; ++j) {
        transform_step<C, true>(grid.data(), padded, std::int64_t{1} << (j - 1), threads);
    }
}

template <Coefficient C>
void inverse_s_transform(std::span<C> grid, const Dims3& padded, int levels, int threads) {
    check_grid(grid.size(), padded, levels);
    for (int j = levels; j >= 1; --j) {
        transform_step<C, false>(grid.data(), padded, std::int64_t{1} << (j - 1), threads);
    }
}

template void forward_s_transform(std::span<std::int32_t>, const Dims3&, int, int);
template void forward_s_transform(std::span<float>, const Dims3&, int, int);
template void inverse_s_transform(std::span<std::int32_t>, const Dims3&, int, int);
template void inverse_s_transform(std::span<float>, const Dims3&, int, int);

}  // namespace fovea::common
