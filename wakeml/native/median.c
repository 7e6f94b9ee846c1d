/* A median plan (wakeml/physics/median.py) run on blocks of rows.
 *
 * The plan is a list of elementwise minimum and maximum steps over planes shifted by
 * rows and columns. Run one step at a time over the whole image, each step writes a
 * full plane, and a 5 x 5 median keeps about twenty such planes in flight; inductor
 * fuses them no better, because each step reads the one before at shifted columns.
 * Here every step runs on a block of a few output rows before the next block starts,
 * so the live planes (a few rows each) stay in the core's cache.
 *
 * Steps: 0 rows (the padded image's rows a .. a + H), 1 cols (node a from column b),
 * 2 min, 3 max. slot[i] is the scratch row block a min or max step writes (chosen in
 * Python so that a block is reused once no later step reads it).
 *
 * The minimum is written as (x < y ? x : y), which compilers emit as the vector minimum
 * instruction; it differs from torch.minimum only where a value is NaN, so the caller
 * sends an image with a NaN to torch instead: the plan returns 2 for it, 1 where it could not
 * allocate its list of nodes, 0 once done.
 *
 * The entry points check nothing: the caller (wakeml/physics/median_native.py) passes an odd
 * window, a contiguous image padded by exactly size - 1 rows and columns, a plan built for that
 * size, block >= 1, and scratch of slots * block * padded_width values.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

enum { ROWS = 0, COLS = 1, MIN = 2, MAX = 3 };

#define DEFINE_HAS_NAN(T, NAME)                                                                    \
    static int NAME(const T *values, int64_t count) {                                              \
        int found = 0;                                                                             \
        for (int64_t i = 0; i < count; ++i) found |= values[i] != values[i];                       \
        return found;                                                                              \
    }

DEFINE_HAS_NAN(float, wakeml_median_plan_f32_has_nan)
DEFINE_HAS_NAN(double, wakeml_median_plan_f64_has_nan)

#define DEFINE_PLAN(T, NAME)                                                                       \
    int NAME(const T *padded, T *out, int64_t images, int64_t padded_height,                       \
             int64_t padded_width, int64_t height, int64_t width, int64_t steps,                   \
             const int32_t *op, const int32_t *first, const int32_t *second,                       \
             const int32_t *excess, const int32_t *slot, int64_t result, int64_t block,            \
             T *store) {                                                                           \
        const int64_t pitch = padded_width;                                                        \
        if (NAME##_has_nan(padded, images * padded_height * pitch)) return 2;                      \
        const T **node = (const T **)malloc((size_t)steps * sizeof(T *));                          \
        if (node == NULL) return 1;                                                                \
        for (int64_t image = 0; image < images; ++image) {                                         \
            const T *source = padded + image * padded_height * pitch;                              \
            T *target = out + image * height * width;                                              \
            for (int64_t top = 0; top < height; top += block) {                                    \
                const int64_t rows = height - top < block ? height - top : block;                  \
                for (int64_t i = 0; i < steps; ++i) {                                              \
                    /* rows - 1 whole rows and the last row's used columns */                      \
                    const int64_t n = (rows - 1) * pitch + width + excess[i];                      \
                    if (op[i] == ROWS) {                                                           \
                        node[i] = source + (top + first[i]) * pitch;                               \
                    } else if (op[i] == COLS) {                                                    \
                        node[i] = node[first[i]] + second[i];                                      \
                    } else {                                                                       \
                        T *restrict d = store + slot[i] * block * pitch;                           \
                        const T *restrict x = node[first[i]];                                      \
                        const T *restrict y = node[second[i]];                                     \
                        if (op[i] == MIN) {                                                        \
                            for (int64_t c = 0; c < n; ++c) d[c] = x[c] < y[c] ? x[c] : y[c];      \
                        } else {                                                                   \
                            for (int64_t c = 0; c < n; ++c) d[c] = x[c] > y[c] ? x[c] : y[c];      \
                        }                                                                          \
                        node[i] = d;                                                               \
                    }                                                                              \
                }                                                                                  \
                for (int64_t r = 0; r < rows; ++r)                                                 \
                    memcpy(target + (top + r) * width, node[result] + r * pitch,                   \
                           (size_t)width * sizeof(T));                                             \
            }                                                                                      \
        }                                                                                          \
        free(node);                                                                                \
        return 0;                                                                                  \
    }

DEFINE_PLAN(float, wakeml_median_plan_f32)
DEFINE_PLAN(double, wakeml_median_plan_f64)
