/* Speckle and thermal noise (N1, N5, docs/physics.md §5; wakeml/physics/speckle.py,
 * speckled_intensity) drawn from uniforms through binade tables of their quantile functions
 * (wakeml/physics/binade_quantile.py), in one pass over the image.
 *
 * noisy = intensity * (float)(Q_1(u_1) [* Q_2(u_2)]) [+ mean * (float)Q_n(v)]
 *
 * with the intensity, the mean and the result in single precision and the factors in double,
 * as the tensor version has them (built with -ffp-contract=off: no multiply-add). A table is
 * (4, 2 PER_SIDE) doubles, a row per power of r; the u < 1/2 side's intervals, then the other's.
 * A uniform's interval and its place r in it are read off the bits of x = u or 1 - u: the
 * biased exponent and the next SUB_BITS mantissa bits, counted from x = 2^-53, number the
 * interval, and the remaining FRACTION_BITS bits are r. x is held between 2^-53 and 1/2 by
 * integer compares of its bits, so any input (0, NaN, a value outside [0, 1)) reads a node of
 * the table and no index leaves it; the selects are written on the bits so that the loop has no
 * branch (a branch on the side mispredicts every other sample) and is vectorised with gathers
 * where the processor has them.
 *
 * Returns 0, or 3 where the caller's layout (per_side) is not this file's or draws is not 1 or 2. The caller
 * (wakeml/physics/speckle_native.py) passes contiguous arrays: intensity (images, pixels),
 * speckle_uniforms (images, draws, pixels) with draws 1 or 2, speckle_tables (draws, 4,
 * 2 per_side), and, for thermal noise, noise_mean (images), noise_uniforms (images, pixels) and
 * noise_table (4, 2 per_side), or three null pointers for none.
 */
#include <stdint.h>
#include <string.h>

#define SUB_BITS 7
#define FRACTION_BITS (52 - SUB_BITS)
#define BINADES 52
#define PER_SIDE ((BINADES << SUB_BITS) + 1)
#define ROW (2 * PER_SIDE)
#define SMALLEST_BITS 0x3CA0000000000000ULL /* 2^-53 */
#define HALF_BITS 0x3FE0000000000000ULL     /* 1/2 */

static inline uint64_t bits_of(double x) {
    uint64_t bits;
    memcpy(&bits, &x, sizeof bits);
    return bits;
}

/* Q(u) from a binade table. */
static inline double quantile(const double *restrict table, double u) {
    const uint64_t u_bits = bits_of(u), rest_bits = bits_of(1.0 - u);
    const uint64_t upper = u_bits >= HALF_BITS; /* u >= 1/2 for u >= 0; also NaN and u < 0 */
    uint64_t x = u_bits ^ ((u_bits ^ rest_bits) & (0u - upper));
    x = x < SMALLEST_BITS ? SMALLEST_BITS : x;
    x = x > HALF_BITS ? HALF_BITS : x;
    const int64_t at = (int64_t)(upper * PER_SIDE + ((x - SMALLEST_BITS) >> FRACTION_BITS));
    const double r =
        (double)(int64_t)(x & ((1ULL << FRACTION_BITS) - 1u)) * (1.0 / (double)(1ULL << FRACTION_BITS));
    return ((table[3 * ROW + at] * r + table[2 * ROW + at]) * r + table[ROW + at]) * r + table[at];
}

/* One image; draws and noise are constants where it is inlined, so each case has its own loop. */
static inline void speckled(const float *restrict intensity, const double *restrict uniforms,
                            const double *restrict tables, int64_t draws, float mean,
                            const double *restrict noise_uniforms, const double *restrict noise_table,
                            int noise, float *restrict out, int64_t pixels) {
    const double *restrict second = uniforms + pixels;
    for (int64_t i = 0; i < pixels; ++i) {
        double factor = quantile(tables, uniforms[i]);
        if (draws == 2) factor = factor * quantile(tables + 4 * ROW, second[i]);
        float noisy = intensity[i] * (float)factor;
        if (noise) noisy = noisy + mean * (float)quantile(noise_table, noise_uniforms[i]);
        out[i] = noisy;
    }
}

int wakeml_speckle_f32(const float *intensity, const double *speckle_uniforms,
                       const double *speckle_tables, int64_t draws, const float *noise_mean,
                       const double *noise_uniforms, const double *noise_table, float *out,
                       int64_t images, int64_t pixels, int64_t per_side) {
    if (per_side != PER_SIDE || (draws != 1 && draws != 2)) return 3;
    const int noise = noise_mean != 0;
    for (int64_t b = 0; b < images; ++b) {
        const float *in = intensity + b * pixels;
        const double *u = speckle_uniforms + b * draws * pixels;
        const double *v = noise ? noise_uniforms + b * pixels : 0;
        const float mean = noise ? noise_mean[b] : 0.0f;
        float *o = out + b * pixels;
        if (draws == 1 && noise) speckled(in, u, speckle_tables, 1, mean, v, noise_table, 1, o, pixels);
        else if (draws == 1) speckled(in, u, speckle_tables, 1, 0.0f, 0, 0, 0, o, pixels);
        else if (noise) speckled(in, u, speckle_tables, 2, mean, v, noise_table, 1, o, pixels);
        else speckled(in, u, speckle_tables, 2, 0.0f, 0, 0, 0, o, pixels);
    }
    return 0;
}
