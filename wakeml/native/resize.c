/* The resize to the output grid (wakeml/physics/resolution.py, resize_images): out = R X C^T,
 * clamped at 0, with R (out_height x height) and C (out_width x width) the sparse weights of
 * torch's antialiased bicubic interpolation, given in CSR form (offsets, column indices, values).
 *
 * The tensor version makes each product a sparse matrix times a dense one, with a transposed
 * copy between them; here each image takes four passes over a few hundred kilobytes that stay in
 * the core's cache:
 *
 *   A = R X           (out_height x width): each row a weighted sum of whole rows of X;
 *   B = A^T           (width x out_height);
 *   D = C B           (out_width x out_height), rows of B summed as in the first pass;
 *   out = max(D^T, 0) (out_height x out_width).
 *
 * A row of A or D is made a block of columns at a time, its sums held in registers while the
 * weighted rows are added (2.5 times quicker than adding each row into memory), and each output value is the sum of
 * its CSR entries in their order from 0, as the sparse product adds them (built with
 * -ffp-contract=off: no multiply-add), so the two agree to float rounding (on the machine that
 * built this, bit for bit). The transposes go through 16 x 16 tiles, writing contiguously. The
 * clamp keeps a NaN, as torch's clamp_min does.
 *
 * The caller (wakeml/physics/resize_native.py) passes contiguous images (count, height, width),
 * out (count, out_height, out_width), scratch of out_height * width * 2 + out_width * out_height
 * values, and column indices inside the images. Returns 0.
 */
#include <stdint.h>

#define TILE 16
#ifdef __AVX512F__
#define BLOCK_BYTES 512 /* the sums of a block of columns: 8 of AVX-512's 32 registers */
#else
#define BLOCK_BYTES 256 /* 8 of AVX2's 16 registers, leaving room for the weights */
#endif

#define DEFINE_RESIZE(T, NAME)                                                                     \
    /* target's row i (columns values) = sum over p of weight[p] source's row index[p], a block of */ \
    /* columns at a time with its sums held in registers */                                        \
    static void NAME##_rows(const T *restrict source, T *restrict target, int64_t columns,         \
                            int64_t rows, const int32_t *restrict offsets,                         \
                            const int32_t *restrict index, const T *restrict weight) {             \
        enum { BLOCK = BLOCK_BYTES / sizeof(T) };                                                  \
        for (int64_t i = 0; i < rows; ++i) {                                                       \
            const int32_t first = offsets[i], end = offsets[i + 1];                                \
            for (int64_t c0 = 0; c0 < columns; c0 += BLOCK) {                                      \
                const int64_t n = columns - c0 < BLOCK ? columns - c0 : BLOCK;                     \
                T sum[BLOCK];                                                                      \
                for (int64_t c = 0; c < BLOCK; ++c) sum[c] = 0;                                    \
                for (int32_t p = first; p < end; ++p) {                                            \
                    const T w = weight[p];                                                         \
                    const T *restrict s = source + (int64_t)index[p] * columns + c0;               \
                    if (n == BLOCK) {                                                              \
                        for (int64_t c = 0; c < BLOCK; ++c) sum[c] = sum[c] + w * s[c];            \
                    } else {                                                                       \
                        for (int64_t c = 0; c < n; ++c) sum[c] = sum[c] + w * s[c];                \
                    }                                                                              \
                }                                                                                  \
                for (int64_t c = 0; c < n; ++c) target[i * columns + c0 + c] = sum[c];             \
            }                                                                                      \
        }                                                                                          \
    }                                                                                              \
                                                                                                   \
    /* out (columns x rows) = in (rows x columns) transposed, clamped at 0 if asked */             \
    static void NAME##_transpose(const T *restrict in, T *restrict out, int64_t rows,              \
                                 int64_t columns, int clamp) {                                     \
        for (int64_t r0 = 0; r0 < rows; r0 += TILE) {                                              \
            const int64_t r1 = r0 + TILE < rows ? r0 + TILE : rows;                                \
            for (int64_t c0 = 0; c0 < columns; c0 += TILE) {                                       \
                const int64_t c1 = c0 + TILE < columns ? c0 + TILE : columns;                      \
                for (int64_t c = c0; c < c1; ++c) {                                                \
                    T *restrict o = out + c * rows;                                                \
                    if (clamp) {                                                                   \
                        for (int64_t r = r0; r < r1; ++r) {                                        \
                            const T v = in[r * columns + c];                                       \
                            o[r] = v < 0 ? 0 : v;                                                  \
                        }                                                                          \
                    } else {                                                                       \
                        for (int64_t r = r0; r < r1; ++r) o[r] = in[r * columns + c];              \
                    }                                                                              \
                }                                                                                  \
            }                                                                                      \
        }                                                                                          \
    }                                                                                              \
                                                                                                   \
    int NAME(const T *images, T *out, T *scratch, int64_t count, int64_t height, int64_t width,    \
             int64_t out_height, int64_t out_width, const int32_t *row_offsets,                    \
             const int32_t *row_index, const T *row_weight, const int32_t *column_offsets,         \
             const int32_t *column_index, const T *column_weight) {                                \
        T *a = scratch, *b = scratch + out_height * width, *d = b + out_height * width;            \
        for (int64_t image = 0; image < count; ++image) {                                          \
            NAME##_rows(images + image * height * width, a, width, out_height, row_offsets,        \
                        row_index, row_weight);                                                    \
            NAME##_transpose(a, b, out_height, width, 0);                                          \
            NAME##_rows(b, d, out_height, out_width, column_offsets, column_index,                 \
                        column_weight);                                                            \
            NAME##_transpose(d, out + image * out_height * out_width, out_width, out_height, 1);   \
        }                                                                                          \
        return 0;                                                                                  \
    }

DEFINE_RESIZE(float, wakeml_resize_f32)
DEFINE_RESIZE(double, wakeml_resize_f64)
