/* Float64 uniforms in [0, 1) from a torch CPU generator's Mersenne Twister (Matsumoto and
 * Nishimura 1998, MT19937), the numbers torch's Tensor.uniform_(0, 1) gives, bit for bit, and
 * the generator's state moved on as torch moves it.
 *
 * The state is the bytes of torch.Generator.get_state(): the initial seed (uint64), left and
 * seeded (int32), next (uint64), the 624 state words (each held in a uint64), then torch's
 * cached normal samples, which this does not touch. Torch draws a word by
 *
 *   if (--left == 0) { twist the state; left = 624; next = 0; }
 *   y = state[next++], tempered,
 *
 * and a double from two words: ((first << 32 | second) & (2^53 - 1)) * 2^-53. Here whole runs
 * of words are tempered between twists, in vector loops, straight into the output's memory
 * (two words to a double), and each pair is then made its double in place.
 *
 * The caller (wakeml/physics/uniforms_native.py) passes the state's 5056 bytes, writable, and a
 * contiguous output of count doubles. Returns 0, or 3 where left and next are no place torch's
 * generator can be in, or would read past the state's words (nothing is written).
 */
#include <stdint.h>
#include <string.h>

#define N 624
#define M 397
#define MATRIX_A 0x9908b0dfu
#define UPPER 0x80000000u
#define LOWER 0x7fffffffu
#define LEFT_AT 8
#define NEXT_AT 16
#define WORDS_AT 24

static inline uint32_t twisted(uint32_t u, uint32_t v) {
    const uint32_t mixed = (u & UPPER) | (v & LOWER);
    return (mixed >> 1) ^ ((v & 1u) ? MATRIX_A : 0u);
}

/* The state's next 624 words, as torch's next_state makes them. */
static void twist(uint32_t *restrict s) {
    for (int j = 0; j < N - M; ++j) s[j] = s[j + M] ^ twisted(s[j], s[j + 1]);
    for (int j = N - M; j < N - 1; ++j) s[j] = s[j + M - N] ^ twisted(s[j], s[j + 1]);
    s[N - 1] = s[M - 1] ^ twisted(s[N - 1], s[0]);
}

static void tempered(const uint32_t *restrict s, uint32_t *restrict out, int64_t count) {
    for (int64_t i = 0; i < count; ++i) {
        uint32_t y = s[i];
        y ^= y >> 11;
        y ^= (y << 7) & 0x9d2c5680u;
        y ^= (y << 15) & 0xefc60000u;
        y ^= y >> 18;
        out[i] = y;
    }
}

int wakeml_uniforms_f64(uint8_t *state, double *out, int64_t count) {
    int32_t left;
    uint64_t next;
    memcpy(&left, state + LEFT_AT, sizeof left);
    memcpy(&next, state + NEXT_AT, sizeof next);
    /* torch's states: left 1 (the next draw twists), or left + next = 625 after a twist. */
    if (left < 1 || left > N || next > N || (left > 1 && next + (uint64_t)left > N + 1)) return 3;
    uint32_t s[N];
    for (int j = 0; j < N; ++j) {
        uint64_t word;
        memcpy(&word, state + WORDS_AT + 8 * j, sizeof word);
        s[j] = (uint32_t)word;
    }
    /* The words, two to a double's eight bytes, the first at the lower address. */
    uint32_t *words = (uint32_t *)(void *)out;
    int64_t remaining = 2 * count, at = 0;
    while (remaining > 0) {
        if (left == 1) {
            twist(s);
            left = N + 1; /* the draw's decrement leaves 624, as torch's twist sets it */
            next = 0;
        }
        const int64_t run = remaining < left - 1 ? remaining : left - 1;
        tempered(s + next, words + at, run);
        next += (uint64_t)run;
        left -= (int32_t)run;
        at += run;
        remaining -= run;
    }
    const double scale = 1.0 / 9007199254740992.0; /* 2^-53 */
    for (int64_t i = 0; i < count; ++i) {
        uint64_t pair;
        memcpy(&pair, out + i, sizeof pair);
        const uint64_t bits = ((pair << 32) | (pair >> 32)) & ((1ull << 53) - 1);
        out[i] = (double)bits * scale;
    }
    for (int j = 0; j < N; ++j) {
        const uint64_t word = s[j];
        memcpy(state + WORDS_AT + 8 * j, &word, sizeof word);
    }
    memcpy(state + LEFT_AT, &left, sizeof left);
    memcpy(state + NEXT_AT, &next, sizeof next);
    return 0;
}
