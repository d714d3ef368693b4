/*
 * bench/harness.c -- times the generated batch functions against copies of their own bytes, from C.
 *
 * Compiled into one shared library with codegen/gen/catadioptric.c and the same flags (bench/batch.py);
 * Python only allocates the arrays and reads the times. A round runs each entry once in a fresh random
 * order (interleaved: every entry starts after the others have used the caches); the ratios are taken
 * within a round. Two copies of a function's bytes, both reading every input byte and writing every
 * output byte and flag:
 *   loop   -- a plain C loop over the points (outputs filled from the point's components; flags = 1);
 *   memcpy -- the output arrays filled from the input array by memcpy (cycling over it), flags by memset.
 * The baseline of a round is the faster of the two, so that no slow copy makes a function look fast.
 */
#define _POSIX_C_SOURCE 199309L /* clock_gettime under -std=c99 */
#include <stdint.h>
#include <string.h>
#include <time.h>

#include "catadioptric.h"

enum bench_function {
    BENCH_PROJECTION = 0,
    BENCH_JACOBIAN = 1,
    BENCH_LIFT = 2,
    BENCH_CONIC = 3,
    BENCH_AXES = 4,
    BENCH_FOCI = 5
};

enum bench_entry { BENCH_CALL = 0, BENCH_COPY_LOOP = 1, BENCH_COPY_MEMCPY = 2, BENCH_ENTRIES = 3 };

/* BEGIN CDEF (what bench/batch.py declares to cffi) */
/* one batch call: the function, its parameters and its arrays (out/flag arrays unused by a function are
 * NULL); widths in doubles per point */
typedef struct {
    int function;
    double l, m;
    size_t n;
    const double *in;
    int in_width;
    double *out[2];
    int out_width[2];
    unsigned char *flag[2];
} bench_case;
void bench_rounds(const bench_case *c, int rounds, int reps, uint64_t seed, double *times);
double bench_call_time(const bench_case *c, int reps);
void bench_run(const bench_case *c, int entry);
/* END CDEF */

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void call(const bench_case *c)
{
    switch (c->function) {
    case BENCH_PROJECTION:
        cat_spherical_projection_batch(c->l, c->m, c->n, c->in, c->out[0], c->out[1], c->flag[0], c->flag[1]);
        break;
    case BENCH_JACOBIAN:
        cat_projection_jacobian_batch(c->l, c->m, c->n, c->in, c->out[0], c->out[1], c->flag[0]);
        break;
    case BENCH_LIFT:
        cat_lift_batch(c->l, c->m, c->n, c->in, c->out[0], c->flag[0]);
        break;
    case BENCH_CONIC:
        cat_line_image_conic_batch(c->l, c->m, c->n, c->in, c->out[0], c->flag[0]);
        break;
    case BENCH_AXES:
        cat_line_image_axes_batch(c->l, c->m, c->n, c->in, c->out[0], c->out[1], c->flag[0]);
        break;
    case BENCH_FOCI:
        cat_line_image_foci_batch(c->l, c->m, c->n, c->in, c->out[0], c->flag[0]);
        break;
    default:
        break;
    }
}

/* The plain loop with the widths as constants (as the batch loops have them): out_k[w i + j] takes the
 * point's component j mod d. */
#define COPY_LOOP(NAME, D, W0, W1, F1)                                                                     \
    static void NAME(const bench_case *c)                                                                 \
    {                                                                                                     \
        const double *restrict in = c->in;                                                                \
        double *restrict o0 = c->out[0];                                                                  \
        double *restrict o1 = c->out[1];                                                                  \
        unsigned char *restrict f0 = c->flag[0];                                                          \
        unsigned char *restrict f1 = c->flag[1];                                                          \
        size_t i;                                                                                         \
        int j;                                                                                            \
        for (i = 0; i < c->n; ++i) {                                                                      \
            for (j = 0; j < (W0); ++j) o0[(W0) * i + j] = in[(D) * i + j % (D)];                          \
            for (j = 0; j < (W1); ++j) o1[(W1) * i + j] = in[(D) * i + (j + (W0)) % (D)];                 \
            f0[i] = 1;                                                                                    \
            if (F1) f1[i] = 1;                                                                            \
        }                                                                                                 \
    }

COPY_LOOP(copy_projection, 3, 2, 2, 1)
COPY_LOOP(copy_jacobian, 3, 6, 4, 0)
COPY_LOOP(copy_lift, 2, 3, 0, 0)
COPY_LOOP(copy_conic, 3, 9, 0, 0)
COPY_LOOP(copy_axes, 3, 2, 2, 0)
COPY_LOOP(copy_foci, 3, 4, 0, 0)

static void copy_loop(const bench_case *c)
{
    switch (c->function) {
    case BENCH_PROJECTION: copy_projection(c); break;
    case BENCH_JACOBIAN: copy_jacobian(c); break;
    case BENCH_LIFT: copy_lift(c); break;
    case BENCH_CONIC: copy_conic(c); break;
    case BENCH_AXES: copy_axes(c); break;
    case BENCH_FOCI: copy_foci(c); break;
    default: break;
    }
}

static void copy_memcpy(const bench_case *c)
{
    const size_t in_bytes = c->n * (size_t)c->in_width * sizeof(double);
    int k;
    for (k = 0; k < 2; ++k) {
        if (c->out[k]) {
            const size_t bytes = c->n * (size_t)c->out_width[k] * sizeof(double);
            size_t done = 0;
            while (done < bytes) {
                const size_t part = bytes - done < in_bytes ? bytes - done : in_bytes;
                memcpy((char *)c->out[k] + done, c->in, part);
                done += part;
            }
        }
        if (c->flag[k]) memset(c->flag[k], 1, c->n);
    }
}

static void run(const bench_case *c, int entry)
{
    if (entry == BENCH_CALL) call(c);
    else if (entry == BENCH_COPY_LOOP) copy_loop(c);
    else copy_memcpy(c);
}

/*
 * bench_rounds -- `rounds` rounds; in each, every entry runs `reps` times in turn, in a random order
 * (seeded), and its time per run is written to times[BENCH_ENTRIES * round + entry] (seconds).
 */
void bench_rounds(const bench_case *c, int rounds, int reps, uint64_t seed, double *times)
{
    int r, e, k, t;
    for (r = 0; r < rounds; ++r) {
        int order[BENCH_ENTRIES] = {0, 1, 2};
        for (e = BENCH_ENTRIES - 1; e > 0; --e) { /* Fisher-Yates with an xorshift generator */
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            k = (int)(seed % (uint64_t)(e + 1));
            t = order[e];
            order[e] = order[k];
            order[k] = t;
        }
        for (e = 0; e < BENCH_ENTRIES; ++e) {
            const double t0 = now();
            for (k = 0; k < reps; ++k) run(c, order[e]);
            times[BENCH_ENTRIES * r + order[e]] = (now() - t0) / reps;
        }
    }
}

/* the time per call of `reps` back-to-back calls of the batch function (the C work of a Python call) */
double bench_call_time(const bench_case *c, int reps)
{
    int k;
    const double t0 = now();
    for (k = 0; k < reps; ++k) call(c);
    return (now() - t0) / reps;
}

/* one run of one entry (the tests check that each copy moves the bytes it claims) */
void bench_run(const bench_case *c, int entry)
{
    run(c, entry);
}
