/* The yardstick of `make bench`: the tight velocity-Verlet loop a physicist
 * would write in C for the same chain (steel grains R = 6 mm, steel left
 * wall, D_w = 19 right wall), compiled -O3 -march=native. Prints ns per
 * grain-step for the kernel alone (no output), like benches/kernel.rs.
 *
 * usage: baseline N ALL_KICKED DT STEPS [MEMBERS]
 *
 * With MEMBERS, the same integration runs MEMBERS times one after another
 * (each from the initial state), as a C code would run the members of an
 * ensemble; the time is per member-grain-step.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

int main(int argc, char **argv) {
    if (argc != 5 && argc != 6) {
        fprintf(stderr, "usage: %s N ALL_KICKED DT STEPS [MEMBERS]\n", argv[0]);
        return 2;
    }
    int n = atoi(argv[1]);
    int all = atoi(argv[2]);
    double dt = atof(argv[3]);
    long steps = atol(argv[4]);
    int members = argc == 6 ? atoi(argv[5]) : 1;
    double Y = 193.0, s = 0.305, rho = 7.82, R = 6.0, v0 = 9.899e-5;
    double Dg = 0.75 * 2.0 * (1.0 - s * s) / Y, Dw = 19.0;
    double m = rho * 4.0 / 3.0 * M_PI * R * R * R;
    double *x = calloc(n + 2, sizeof *x), *v = calloc(n + 2, sizeof *v);
    double *a = calloc(n + 2, sizeof *a), *c = calloc(n + 1, sizeof *c);
    double *f = calloc(n + 1, sizeof *f);
    /* contact k joins k and k+1; 0 and n+1 are the walls (x = 0) */
    c[0] = 2.5 * 2.0 / (5.0 * Dg) * sqrt(R);
    c[n] = 2.5 * 2.0 / (5.0 * Dw) * sqrt(R);
    for (int k = 1; k < n; k++) c[k] = 2.5 * 2.0 / (5.0 * Dg) * sqrt(R / 2.0);
    double inv_m = 1.0 / m;
    struct timespec t0, t1;
    double ns = 0.0;
    for (int member = 0; member < members; member++) {
        for (int i = 0; i <= n + 1; i++) x[i] = 0.0;
        for (int i = 1; i <= n; i++) v[i] = all ? ((i % 2) ? v0 : -v0) : (i == 1 ? v0 : 0.0);
        /* forces at t = 0 */
        for (int k = 0; k <= n; k++) {
            double d = x[k] - x[k + 1];
            f[k] = d > 0.0 ? c[k] * d * sqrt(d) : 0.0;
        }
        for (int i = 1; i <= n; i++) a[i] = (f[i - 1] - f[i]) * inv_m;
        for (int pass = 0; pass < 2; pass++) { /* pass 0 warms up */
            clock_gettime(CLOCK_MONOTONIC, &t0);
            long todo = pass == 0 ? 20000 : steps;
            for (long step = 0; step < todo; step++) {
                for (int i = 1; i <= n; i++) {
                    v[i] += 0.5 * dt * a[i];
                    x[i] += dt * v[i];
                }
                for (int k = 0; k <= n; k++) {
                    double d = x[k] - x[k + 1];
                    f[k] = d > 0.0 ? c[k] * d * sqrt(d) : 0.0;
                }
                for (int i = 1; i <= n; i++) {
                    a[i] = (f[i - 1] - f[i]) * inv_m;
                    v[i] += 0.5 * dt * a[i];
                }
            }
            clock_gettime(CLOCK_MONOTONIC, &t1);
        }
        ns += (t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec);
    }
    double e = 0.0;
    for (int i = 1; i <= n; i++) e += 0.5 * m * v[i] * v[i];
    printf("%.3f ns per %sgrain-step (C -O3 -march=native; K = %.6e)\n",
           ns / ((double)steps * n * members), members > 1 ? "member-" : "", e);
    return 0;
}
