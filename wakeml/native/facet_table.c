/* The facet NRCS read off its table (R6-R8, R16, docs/physics.md §4.2-4.3 and §3.8;
 * wakeml/physics/facet_table.py, nrcs_from_table), in one pass over the image.
 *
 * Per pixel: the slopes' places on the table's nodes, a bilinear read of each channel's
 * logarithm, its exponential, then the turbulent wake's damping d, the breaking zones' share q
 * and the hydrodynamic modulation h:
 *
 *   b = exp(T_0) (1 - d),  sigma = lerp(b, exp(T_1), q (1 - d)),  sigma *= max(1 + h, 0).
 *
 * The places, the read and the mixing are the tensor version's arithmetic in its order
 * (addcmul's, then grid_sample's vectorised CPU kernel's: bilinear, border padding,
 * align_corners; then torch.lerp's), with fused multiply-adds where torch's vectorised kernels
 * have them: the read then equals grid_sample's bit for bit (as measured on an AMD EPYC of x86
 * family 26), and is within float rounding of it elsewhere. The exponential is this file's: a
 * degree-7 polynomial on [-ln2/2, ln2/2] and a power of two in two halves, so that results down
 * to the subnormals come out, within two units in the last place (tested). Everything is
 * single precision, built with -ffp-contract=off (no other multiply-add). An index is clamped
 * onto the table before it is read, so no slope (infinite, NaN) reads outside it; a NaN in a
 * table, the damping or the modulation gives a NaN, as it does in the tensor version. The loop
 * has no branch, and where the processor gathers it is vectorised.
 *
 * The caller (wakeml/physics/facet_table_native.py) passes contiguous arrays: the slopes
 * (images, pixels), the tables (images, channels, nodes, nodes) with channels 1 or 2 (the
 * second, r sigma_wb, only with zones), the places' offset and scale per image and axis
 * (images, 4: x offset, x scale, y offset, y scale), hydrodynamic and damping (images, pixels)
 * or null, zones' q (images) or null. Returns 0, or 3 where channels is not 1 with no zones
 * and 2 with them, or nodes is not within [2, MAX_NODES].
 */
#include <stdint.h>
#include <string.h>

/* The flat indices of a table's nodes are 32-bit (gathers of 16 at once). */
#define MAX_NODES 46340

static inline float from_bits(uint32_t bits) {
    float x;
    memcpy(&x, &bits, sizeof x);
    return x;
}

/* e^x for single precision: x = k ln2 + r, e^r by Horner, 2^k as two powers of two. */
static inline float exp_f32(float x) {
    /* Held to [-104, 89] for k (also a NaN, so that k is a whole number in [-150, 128]): past
     * e^88.72 the result is infinite and below e^-103.98 zero either way. */
    const float held = x > -104.0f ? (x < 89.0f ? x : 89.0f) : -104.0f;
    /* Adding and taking away 1.5 2^23 rounds to the nearest integer (ties to even). */
    const float k = (held * 1.44269504088896341f + 12582912.0f) - 12582912.0f;
    /* ln2 in two parts (Cody and Waite's), the first with few bits, so that k times it is exact. */
    const float r = (held - k * 0.693145751953125f) - k * 1.428606765330187045e-06f;
    float p = 1.0f / 5040.0f;
    p = p * r + 1.0f / 720.0f;
    p = p * r + 1.0f / 120.0f;
    p = p * r + 1.0f / 24.0f;
    p = p * r + 1.0f / 6.0f;
    p = p * r + 0.5f;
    p = p * r + 1.0f;
    p = p * r + 1.0f;
    const int32_t whole = (int32_t)k, half = whole / 2;
    const float value = p * from_bits((uint32_t)(half + 127) << 23) * from_bits((uint32_t)(whole - half + 127) << 23);
    return x == x ? value : x;
}

/* a b + c as torch's vectorised CPU kernels have it: fused where the processor multiplies and adds
 * in one instruction (they are built so), else rounded twice, as their plain build does. */
static inline float multiply_add(float a, float b, float c) {
#if defined(__FMA__) || defined(__aarch64__)
    return __builtin_fmaf(a, b, c);
#else
    return a * b + c;
#endif
}

/* The bilinear read of one channel at a cell's corners, in grid_sample's order. */
static inline float bilinear(const float *restrict t, int32_t at, int32_t row, float nw, float ne,
                             float sw, float se) {
    return multiply_add(t[at + row + 1], se,
                        multiply_add(t[at + row], sw, multiply_add(t[at + 1], ne, t[at] * nw)));
}

/* One image; the flags are constants where it is inlined, so each case has its own loop. zones: 0
 * none, 1 a weight per pixel (damped), 2 or 3 one weight for the image, nearer the start or the
 * end (a condition the loop cannot hold and still be vectorised). */
static inline void read_image(const float *restrict sx, const float *restrict sy, int64_t pixels,
                              const float *restrict table, int64_t nodes, const float *restrict axes,
                              const float *restrict hydro, const float *restrict damping, float q,
                              int with_hydro, int with_damping, int with_zones, float *restrict out) {
    const float top = (float)(nodes - 1), half_top = (float)(nodes - 1) / 2.0f;
    const int32_t last = (int32_t)nodes - 2, row = (int32_t)nodes;
    const float *restrict breaking = table + nodes * nodes;
    const float off_x = axes[0], scale_x = axes[1], off_y = axes[2], scale_y = axes[3];
    for (int64_t i = 0; i < pixels; ++i) {
        /* grid_sample's x is the table's last axis (slope_y), its y the first (slope_x). */
        float x = (multiply_add(sy[i], scale_y, off_y) + 1.0f) * half_top;
        float y = (multiply_add(sx[i], scale_x, off_x) + 1.0f) * half_top;
        x = x > 0.0f ? x : 0.0f;
        x = x < top ? x : top;
        y = y > 0.0f ? y : 0.0f;
        y = y < top ? y : top;
        int32_t column = (int32_t)x, line = (int32_t)y;
        /* On the last node, the cell before it, read with its far corner's weight 1. */
        column = column < last ? column : last;
        line = line < last ? line : last;
        const float w = x - (float)column, e = 1.0f - w, n = y - (float)line, s = 1.0f - n;
        const float nw = s * e, ne = s * w, sw = n * e, se = n * w;
        const int32_t at = line * row + column;
        float sigma = exp_f32(bilinear(table, at, row, nw, ne, sw, se));
        float keep = 1.0f;
        if (with_damping) {
            keep = 1.0f - damping[i];
            sigma = sigma * keep;
        }
        if (with_zones) {
            const float zone = exp_f32(bilinear(breaking, at, row, nw, ne, sw, se));
            const float weight = with_damping ? q * keep : q;
            /* torch.lerp's vectorised form, exact at either end: from the nearer one, both forms'
             * terms worked out before the choice, so that it is a select, not a branch. */
            const float from_end = weight - 1.0f;
            const int near_start = with_zones == 1 ? __builtin_fabsf(weight) < 0.5f : with_zones == 2;
            const float coefficient = near_start ? weight : from_end, base = near_start ? sigma : zone;
            sigma = multiply_add(coefficient, zone - sigma, base);
        }
        if (with_hydro) {
            float modulation = 1.0f + hydro[i];
            modulation = modulation < 0.0f ? 0.0f : modulation;
            sigma = sigma * modulation;
        }
        out[i] = sigma;
    }
}

int wakeml_facet_table_f32(const float *restrict slope_x, const float *restrict slope_y, int64_t images,
                           int64_t pixels, const float *restrict tables, int64_t channels, int64_t nodes,
                           const float *restrict axes, const float *restrict hydro,
                           const float *restrict damping, const float *restrict zones,
                           float *restrict out) {
    if (channels != (zones ? 2 : 1) || nodes < 2 || nodes > MAX_NODES) return 3;
    for (int64_t image = 0; image < images; ++image) {
        const int64_t first = image * pixels;
        const float *sx = slope_x + first, *sy = slope_y + first;
        const float *table = tables + image * channels * nodes * nodes, *place = axes + 4 * image;
        const float *h = hydro ? hydro + first : 0, *d = damping ? damping + first : 0;
        const float q = zones ? zones[image] : 0.0f;
        const int form = !zones ? 0 : damping ? 1 : __builtin_fabsf(q) < 0.5f ? 2 : 3;
        float *o = out + first;
#define READ(H, D, Z) read_image(sx, sy, pixels, table, nodes, place, h, d, q, H, D, Z, o)
        switch (4 * form + 2 * (damping != 0) + (hydro != 0)) {
        case 0: READ(0, 0, 0); break;
        case 1: READ(1, 0, 0); break;
        case 2: READ(0, 1, 0); break;
        case 3: READ(1, 1, 0); break;
        case 6: READ(0, 1, 1); break;
        case 7: READ(1, 1, 1); break;
        case 8: READ(0, 0, 2); break;
        case 9: READ(1, 0, 2); break;
        case 12: READ(0, 0, 3); break;
        default: READ(1, 0, 3); break;
        }
#undef READ
    }
    return 0;
}
