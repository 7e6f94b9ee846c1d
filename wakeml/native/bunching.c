/* Velocity bunching (R12, docs/physics.md §4.4; wakeml/physics/bunching.py, velocity_bunching),
 * a row of cells at a time. Shifts are in metres, positions in cells: half_per_spacing is
 * 1 / (2 spacing) [1/m], min_width [cells].
 *
 * Cell i of a range line spans the edges i and i + 1; each edge moves by the mean shift of the
 * two cells beside it, and the cell's return is spread uniformly over its displaced interval
 * [low, high]. The spread is deposited at the interval's ends, with linear weights on the edge
 * below each end and the next one, and one running sum along azimuth turns the deposits into
 * each bin's amount. The azimuth axis is periodic: deposits wrap modulo the rows, and the
 * constant that a wrapped interval leaves on its range line is fixed by conserving the line's
 * total return.
 *
 * The tensor version runs this as about twenty passes over the grid and four scatters. Here a
 * row of cells is worked out (one vectorised loop) and deposited (one scalar loop) before the
 * next, and the deposits land within a few tens of rows of it, in the core's cache.
 * The elementwise steps are those of the tensor version, in its order and precision (built with
 * -ffp-contract=off: no multiply-add), so the shares are its shares to the bit (a zero's sign
 * aside); the deposits and the running sum add in another order, so the two differ by float
 * rounding. Each range line's totals are summed in double precision.
 *
 * An edge whose magnitude reaches 2^40 cells, or that is not finite, is found from its exponent
 * bits (a float comparison there would keep the loop from being vectorised); its shares are
 * worked out from zero instead, so no conversion overflows, and the kernel returns 2 (the
 * caller refuses the shift). It returns 1 where it could not allocate its rows of scratch, and 0
 * once done.
 *
 * The entry points check nothing else: the caller (wakeml/physics/bunching_native.py) passes
 * contiguous (images, rows, columns) arrays of one precision, rows >= 1 and 1 <= columns <= 2^22
 * (so that an edge below 2^40 times the columns, a flat index, stays below 2^62).
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* Biased exponents from which a value's magnitude is at least 2^40 (NaN and inf included). */
#define F32_LIMIT_EXPONENT (127u + 40u)
#define F64_LIMIT_EXPONENT (1023u + 40u)

/* x where |x| < 2^40, else 0, with *far set to 1: read off the exponent bits of x (a U as wide
 * as T), whose biased exponent sits above BITS mantissa bits under MASK. */
#define DEFINE_NEAR(T, U, BITS, MASK, LIMIT, SUFFIX)                                               \
    static inline T near_##SUFFIX(T x, uint32_t *far) {                                            \
        U bits;                                                                                    \
        memcpy(&bits, &x, sizeof bits);                                                            \
        const U beyond = ((bits >> BITS) & MASK) >= LIMIT;                                         \
        *far |= (uint32_t)beyond;                                                                  \
        bits &= beyond - 1u;                                                                       \
        memcpy(&x, &bits, sizeof bits);                                                            \
        return x;                                                                                  \
    }

DEFINE_NEAR(float, uint32_t, 23, 0xFFu, F32_LIMIT_EXPONENT, f32)
DEFINE_NEAR(double, uint64_t, 52, 0x7FFu, F64_LIMIT_EXPONENT, f64)

/* A flat index of the bins (row * columns + column) wrapped onto [0, size), size = rows * columns:
 * the row taken modulo the rows, the column kept. A compare or two within a period of the grid,
 * as nearly every index is, and the remainder only further out (integer divisions for every
 * index of the rows near the grid's ends had cost a tenth of the kernel's time at fast). */
static inline int64_t wrapped(int64_t flat, int64_t size) {
    const int64_t once = flat < 0 ? flat + size : (flat >= size ? flat - size : flat);
    if (once >= 0 && once < size) return once;
    const int64_t r = flat % size;
    return r < 0 ? r + size : r;
}

#define DEFINE_BUNCHING(T, SUFFIX)                                                                 \
    /* floor of |x| < 2^40: the truncation, one lower for a negative value with a fraction */   \
    static inline T floor_##SUFFIX(T x) {                                                          \
        const T t = (T)(int64_t)x;                                                                 \
        return t - (T)(t > x);                                                                     \
    }                                                                                              \
                                                                                                   \
    /* One row of cells: where each end's lower share falls (the flat index of its edge and   \
     * column in the bins, not yet wrapped), and the four shares; bit 0 of the result is set for \
     * an edge beyond 2^40 cells, bit 1 where an edge lies outside the rows, to be wrapped. */  \
    static uint32_t shares_##SUFFIX(                                                               \
        const T *restrict start_edge, const T *restrict end_edge, const T *restrict cell,         \
        T start_index, T min_width, int64_t rows, int64_t columns, int64_t *restrict low_at,       \
        int64_t *restrict high_at, T *restrict low_lower, T *restrict low_upper,                   \
        T *restrict high_lower, T *restrict high_upper) {                                          \
        uint32_t far = 0, outside = 0;                                                             \
        const T end_index = start_index + (T)1;                                                    \
        for (int64_t c = 0; c < columns; ++c) {                                                    \
            const T start = start_edge[c] + start_index, end = end_edge[c] + end_index;            \
            const T low = start < end ? start : end;                                               \
            T width = (start < end ? end : start) - low;                                           \
            width = width < min_width ? min_width : width;                                         \
            const T high = low + width;                                                            \
            const T density = cell[c] / width;                                                     \
            const T low_edge = floor_##SUFFIX(near_##SUFFIX(low, &far));                           \
            const T high_edge = floor_##SUFFIX(near_##SUFFIX(high, &far));                         \
            const T low_share = (low - low_edge) * density;                                        \
            const T high_share = (high - high_edge) * density;                                     \
            const int64_t a = (int64_t)low_edge, b = (int64_t)high_edge;                           \
            outside |= (uint32_t)(a < 0) | (uint32_t)(b + 1 >= rows);                              \
            low_at[c] = a * columns + c;                                                           \
            high_at[c] = b * columns + c;                                                          \
            low_lower[c] = density - low_share;                                                    \
            low_upper[c] = low_share;                                                              \
            high_lower[c] = high_share - density;                                                  \
            high_upper[c] = high_share;                                                            \
        }                                                                                          \
        return far | (outside << 1);                                                               \
    }                                                                                              \
                                                                                                   \
    int wakeml_bunching_##SUFFIX(const T *sigma, const T *shift, T *out, int64_t images,           \
                                 int64_t rows, int64_t columns, T half_per_spacing,                \
                                 T min_width) {                                                    \
        T *const scratch = (T *)malloc((size_t)(6 * columns) * sizeof(T));                         \
        int64_t *const low_at = (int64_t *)malloc((size_t)(2 * columns) * sizeof(int64_t));        \
        double *const totals = (double *)malloc((size_t)columns * sizeof(double));                 \
        if (scratch == NULL || low_at == NULL || totals == NULL) {                                 \
            free(scratch);                                                                         \
            free(low_at);                                                                          \
            free(totals);                                                                          \
            return 1;                                                                              \
        }                                                                                          \
        T *edge = scratch, *next = scratch + columns;                                              \
        T *const low_lower = scratch + 2 * columns, *const low_upper = scratch + 3 * columns;      \
        T *const high_lower = scratch + 4 * columns, *const high_upper = scratch + 5 * columns;    \
        int64_t *const high_at = low_at + columns;                                                 \
        int status = 0;                                                                            \
        for (int64_t image = 0; image < images && status == 0; ++image) {                          \
            const T *const s = sigma + image * rows * columns;                                     \
            const T *const u = shift + image * rows * columns;                                     \
            T *const bins = out + image * rows * columns;                                          \
            memset(bins, 0, (size_t)(rows * columns) * sizeof(T));                                 \
            /* edge 0 lies between the last cell and the first (periodic) */                     \
            const T *const last = u + (rows - 1) * columns;                                        \
            for (int64_t c = 0; c < columns; ++c) edge[c] = (last[c] + u[c]) * half_per_spacing;   \
            for (int64_t i = 0; i < rows; ++i) {                                                   \
                const T *const here = u + i * columns;                                             \
                const T *const after = u + (i + 1 < rows ? i + 1 : 0) * columns;                   \
                for (int64_t c = 0; c < columns; ++c) next[c] = (here[c] + after[c]) * half_per_spacing; \
                const uint32_t found = shares_##SUFFIX(edge, next, s + i * columns, (T)i,        \
                                                       min_width, rows, columns, low_at, high_at,  \
                                                       low_lower, low_upper, high_lower,           \
                                                       high_upper);                                \
                if (found & 1u) {                                                                  \
                    status = 2;                                                                    \
                    break;                                                                         \
                }                                                                                  \
                if (!(found & 2u)) {                                                               \
                    for (int64_t c = 0; c < columns; ++c) {                                        \
                        T *const at = bins + low_at[c], *const to = bins + high_at[c];             \
                        at[0] += low_lower[c];                                                     \
                        at[columns] += low_upper[c];                                               \
                        to[0] += high_lower[c];                                                    \
                        to[columns] -= high_upper[c];                                              \
                    }                                                                              \
                } else {                                                                           \
                    const int64_t size = rows * columns;                                           \
                    for (int64_t c = 0; c < columns; ++c) {                                        \
                        bins[wrapped(low_at[c], size)] += low_lower[c];                            \
                        bins[wrapped(low_at[c] + columns, size)] += low_upper[c];                  \
                        bins[wrapped(high_at[c], size)] += high_lower[c];                          \
                        bins[wrapped(high_at[c] + columns, size)] -= high_upper[c];                \
                    }                                                                              \
                }                                                                                  \
                T *const swap = edge;                                                              \
                edge = next;                                                                       \
                next = swap;                                                                       \
            }                                                                                      \
            if (status != 0) break;                                                                \
            /* the running sum, and each range line's return minus the sum's */                  \
            for (int64_t c = 0; c < columns; ++c) totals[c] = (double)s[c] - (double)bins[c];      \
            for (int64_t i = 1; i < rows; ++i) {                                                   \
                T *const row = bins + i * columns;                                                 \
                const T *const above = row - columns, *const cell = s + i * columns;               \
                for (int64_t c = 0; c < columns; ++c) {                                            \
                    row[c] += above[c];                                                            \
                    totals[c] += (double)cell[c] - (double)row[c];                                 \
                }                                                                                  \
            }                                                                                      \
            /* the constant per range line that conserves its total return */                    \
            for (int64_t c = 0; c < columns; ++c) next[c] = (T)(totals[c] / (double)rows);         \
            for (int64_t i = 0; i < rows; ++i) {                                                   \
                T *const row = bins + i * columns;                                                 \
                for (int64_t c = 0; c < columns; ++c) row[c] += next[c];                           \
            }                                                                                      \
        }                                                                                          \
        free(scratch);                                                                             \
        free(low_at);                                                                              \
        free(totals);                                                                              \
        return status;                                                                             \
    }

DEFINE_BUNCHING(float, f32)
DEFINE_BUNCHING(double, f64)
