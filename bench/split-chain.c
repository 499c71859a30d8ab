/* Does a single long chain pay for splitting its grains over threads?
 * A measurement, not a kernel of the toolkit (docs/benchmarks.md, "A
 * single long chain split over threads").
 *
 * usage: split-chain N THREADS STEPS
 *   gcc -O3 -march=native -fno-math-errno -pthread -o split-chain bench/split-chain.c -lm
 * (-fno-math-errno lets the force loop vectorise: sqrt stays correctly
 * rounded, so the results are those of the scalar loop)
 *
 * Velocity Verlet on a Hertz chain of N grains between two fixed walls at
 * x = 0 (every grain kicked ±v0, alternating, as the bench's N = 1000
 * system), each step one pass: every contact's force c δ^{3/2} from the
 * displacements of the step before, then each grain's kick and drift.
 * THREADS threads each take a contiguous range of grains, with the
 * contacts at its two ends. A range's end contact needs the neighbouring
 * range's edge grain as it was before this step's drift: each thread
 * publishes its two edge displacements after its drift into the buffer of
 * the step's parity, and the next step reads the other buffer, so one
 * barrier per step suffices and no thread reads a value being written.
 * Every grain sees the same operations in the same order whatever
 * THREADS, so the printed checksum (Σ k·x_k) is the same bit for bit.
 */
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static int grains, threads;
static long steps;
static double *x, *v, *f;
/* edge[parity][2 * range + {0: first grain, 1: last grain}] */
static double *edge[2];
static const double dt = 1e-3, c = 1.0, w = 1.0;

/* A sense-reversing spin barrier for `threads` threads. */
static atomic_int arrived;
static atomic_int released;
static void barrier(int *sense) {
    *sense = !*sense;
    if (atomic_fetch_add(&arrived, 1) == threads - 1) {
        atomic_store(&arrived, 0);
        atomic_store_explicit(&released, *sense, memory_order_release);
    } else {
        while (atomic_load_explicit(&released, memory_order_acquire) != *sense)
            __builtin_ia32_pause();
    }
}

static inline double force(double overlap) {
    return overlap > 0 ? c * overlap * sqrt(overlap) : 0.0;
}

struct range { int id, first, last; };

static void *advance(void *p) {
    const struct range *r = p;
    int first = r->first, last = r->last, sense = 0;
    for (long s = 0; s < steps; s++) {
        const double *in = edge[s & 1];
        double *out = edge[(s + 1) & 1];
        double left = r->id == 0 ? x[first - 1] : in[2 * (r->id - 1) + 1];
        double right = r->id == threads - 1 ? x[last + 1] : in[2 * (r->id + 1)];
        f[first - 1] = force(left - x[first]);
        for (int k = first; k < last; k++)
            f[k] = force(x[k] - x[k + 1]);
        f[last] = force(x[last] - right);
        for (int k = first; k <= last; k++) {
            v[k] += w * (f[k - 1] - f[k]) * dt;
            x[k] += v[k] * dt;
        }
        out[2 * r->id] = x[first];
        out[2 * r->id + 1] = x[last];
        if (threads > 1)
            barrier(&sense);
    }
    return NULL;
}

int main(int argc, char **argv) {
    if (argc != 4) {
        fprintf(stderr, "usage: split-chain N THREADS STEPS\n");
        return 2;
    }
    grains = atoi(argv[1]);
    threads = atoi(argv[2]);
    steps = atol(argv[3]);
    if (grains < 2 || threads < 1 || threads > 64 || threads > grains / 2 || steps < 1) {
        fprintf(stderr, "split-chain: expected N ≥ 2, 1 ≤ THREADS ≤ min(64, N/2), STEPS ≥ 1\n");
        return 2;
    }
    x = calloc(grains + 2, sizeof *x);
    v = calloc(grains + 2, sizeof *v);
    f = calloc(grains + 2, sizeof *f);
    edge[0] = calloc(2 * threads, sizeof *edge[0]);
    edge[1] = calloc(2 * threads, sizeof *edge[1]);
    for (int k = 1; k <= grains; k++)
        v[k] = k % 2 ? 1e-3 : -1e-3;
    pthread_t id[64];
    struct range ranges[64];
    for (int i = 0; i < threads; i++) {
        ranges[i] = (struct range){i, 1 + (int)((long)grains * i / threads),
                                   (int)((long)grains * (i + 1) / threads)};
        edge[0][2 * i] = x[ranges[i].first];
        edge[0][2 * i + 1] = x[ranges[i].last];
    }
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (int i = 0; i < threads; i++)
        pthread_create(&id[i], NULL, advance, &ranges[i]);
    for (int i = 0; i < threads; i++)
        pthread_join(id[i], NULL);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double seconds = (t1.tv_sec - t0.tv_sec) + (t1.tv_nsec - t0.tv_nsec) * 1e-9;
    double checksum = 0;
    for (int k = 1; k <= grains; k++)
        checksum += x[k] * k;
    printf("N = %d, %d threads: %.3f ns per grain-step (%.2f s), checksum %.17g\n", grains,
           threads, seconds / ((double)grains * steps) * 1e9, seconds, checksum);
    return 0;
}
