/* The yardstick of `make bench`: the tight velocity-Verlet loop a physicist
 * would write in C for the same chain, compiled -O3 -march=native. Prints
 * ns per grain-step for the kernel alone (no output), like benches/kernel.rs.
 *
 * usage: baseline [-p P -k K [-g GAMMA]] N ALL_KICKED DT STEPS [MEMBERS]
 *
 * Without -p: Hertz, F = c δ^{3/2} as c·δ·√δ (steel grains R = 6 mm, steel
 * left wall, D_w = 19 right wall).
 *
 * With -p P -k K: the general engine's physics, F = K δ^P by `pow` on every
 * contact, walls included (steel grains R = 6 mm, as chain-sim gives a
 * segment's law to its walls). The loop is the Hertz one with `pow` in
 * place of δ·√δ: half kick + drift, forces, half kick, per step.
 *
 * With -g GAMMA as well: viscous damping, clamped like chain_physics'
 * Damping::total, F = max(0, K δ^P + γ δ̇) while δ > 0, else 0, by the
 * general engine's scheme (crates/chain-sim/src/engine/general.rs): per
 * step, v_{n+1/2} = v_n + (dt/2m) F_n and the drift; the prediction
 * v* = 2 v_{n+1/2} − v_n; the elastic forces K δ^P (one `pow` each, kept)
 * and the whole forces at v*; the closing half kick with them; then the
 * whole forces again at the actual v_{n+1} (the next step's F_n), and the
 * energy dissipated by the trapezoidal rule over the power Σ (F − F_el) δ̇.
 * One `pow` per contact and step, as there.
 *
 * With MEMBERS, the same integration runs MEMBERS times one after another
 * (each from the initial state), as a C code would run the members of an
 * ensemble; the time is per member-grain-step.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static void usage(const char *self) {
    fprintf(stderr, "usage: %s [-p P -k K [-g GAMMA]] N ALL_KICKED DT STEPS [MEMBERS]\n", self);
    exit(2);
}

int main(int argc, char **argv) {
    /* general: -p given; damped: -g given (needs -p) */
    int general = 0, damped = 0;
    double P = 1.5, K = 0.0, gamma = 0.0;
    int arg = 1;
    while (arg + 1 < argc && argv[arg][0] == '-' && argv[arg][1] && !argv[arg][2]) {
        char opt = argv[arg][1];
        double value = atof(argv[arg + 1]);
        if (opt == 'p') general = 1, P = value;
        else if (opt == 'k') K = value;
        else if (opt == 'g') damped = 1, gamma = value;
        else usage(argv[0]);
        arg += 2;
    }
    if ((argc - arg != 4 && argc - arg != 5) || (damped && !general) || (general && !(K > 0.0)))
        usage(argv[0]);
    int n = atoi(argv[arg]);
    int all = atoi(argv[arg + 1]);
    double dt = atof(argv[arg + 2]);
    long steps = atol(argv[arg + 3]);
    int members = argc - arg == 5 ? atoi(argv[arg + 4]) : 1;
    double Y = 193.0, s = 0.305, rho = 7.82, R = 6.0, v0 = 9.899e-5;
    double Dg = 0.75 * 2.0 * (1.0 - s * s) / Y, Dw = 19.0;
    double m = rho * 4.0 / 3.0 * M_PI * R * R * R;
    double *x = calloc(n + 2, sizeof *x), *v = calloc(n + 2, sizeof *v);
    double *a = calloc(n + 2, sizeof *a), *c = calloc(n + 1, sizeof *c);
    double *f = calloc(n + 1, sizeof *f);
    /* damped: the elastic forces, the half-step and the predicted velocities */
    double *e = calloc(n + 1, sizeof *e);
    double *vh = calloc(n + 2, sizeof *vh), *vp = calloc(n + 2, sizeof *vp);
    /* contact k joins k and k+1; 0 and n+1 are the walls (x = 0) */
    if (general) {
        for (int k = 0; k <= n; k++) c[k] = K;
    } else {
        c[0] = 2.5 * 2.0 / (5.0 * Dg) * sqrt(R);
        c[n] = 2.5 * 2.0 / (5.0 * Dw) * sqrt(R);
        for (int k = 1; k < n; k++) c[k] = 2.5 * 2.0 / (5.0 * Dg) * sqrt(R / 2.0);
    }
    double inv_m = 1.0 / m, w = 0.5 * dt * inv_m;
    struct timespec t0, t1;
    double ns = 0.0, dissipated = 0.0;
    for (int member = 0; member < members; member++) {
        for (int i = 0; i <= n + 1; i++) x[i] = 0.0;
        for (int i = 1; i <= n; i++) v[i] = all ? ((i % 2) ? v0 : -v0) : (i == 1 ? v0 : 0.0);
        dissipated = 0.0;
        /* forces at t = 0 */
        double power = 0.0;
        for (int k = 0; k <= n; k++) {
            double d = x[k] - x[k + 1];
            if (!general) {
                f[k] = d > 0.0 ? c[k] * d * sqrt(d) : 0.0;
            } else if (!damped) {
                f[k] = d > 0.0 ? c[k] * pow(d, P) : 0.0;
            } else {
                double rate = v[k] - v[k + 1];
                e[k] = d > 0.0 ? c[k] * pow(d, P) : 0.0;
                f[k] = d > 0.0 ? fmax(0.0, e[k] + gamma * rate) : 0.0;
                power += (f[k] - e[k]) * rate;
            }
        }
        for (int i = 1; i <= n; i++) a[i] = (f[i - 1] - f[i]) * inv_m;
        for (int pass = 0; pass < 2; pass++) { /* pass 0 warms up */
            clock_gettime(CLOCK_MONOTONIC, &t0);
            long todo = pass == 0 ? 20000 : steps;
            if (!damped) {
                for (long step = 0; step < todo; step++) {
                    for (int i = 1; i <= n; i++) {
                        v[i] += 0.5 * dt * a[i];
                        x[i] += dt * v[i];
                    }
                    if (general) {
                        for (int k = 0; k <= n; k++) {
                            double d = x[k] - x[k + 1];
                            f[k] = d > 0.0 ? c[k] * pow(d, P) : 0.0;
                        }
                    } else {
                        for (int k = 0; k <= n; k++) {
                            double d = x[k] - x[k + 1];
                            f[k] = d > 0.0 ? c[k] * d * sqrt(d) : 0.0;
                        }
                    }
                    for (int i = 1; i <= n; i++) {
                        a[i] = (f[i - 1] - f[i]) * inv_m;
                        v[i] += 0.5 * dt * a[i];
                    }
                }
            } else {
                for (long step = 0; step < todo; step++) {
                    for (int i = 1; i <= n; i++) {
                        vh[i] = v[i] + w * (f[i - 1] - f[i]);
                        x[i] += dt * vh[i];
                        vp[i] = 2.0 * vh[i] - v[i];
                    }
                    for (int k = 0; k <= n; k++) {
                        double d = x[k] - x[k + 1];
                        e[k] = d > 0.0 ? c[k] * pow(d, P) : 0.0;
                        f[k] = d > 0.0 ? fmax(0.0, e[k] + gamma * (vp[k] - vp[k + 1])) : 0.0;
                    }
                    for (int i = 1; i <= n; i++) v[i] = vh[i] + w * (f[i - 1] - f[i]);
                    double now = 0.0;
                    for (int k = 0; k <= n; k++) {
                        double d = x[k] - x[k + 1];
                        double rate = v[k] - v[k + 1];
                        f[k] = d > 0.0 ? fmax(0.0, e[k] + gamma * rate) : 0.0;
                        now += (f[k] - e[k]) * rate;
                    }
                    dissipated += 0.5 * dt * (power + now);
                    power = now;
                }
            }
            clock_gettime(CLOCK_MONOTONIC, &t1);
        }
        ns += (t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec);
    }
    double kinetic = 0.0;
    for (int i = 1; i <= n; i++) kinetic += 0.5 * m * v[i] * v[i];
    char law[96] = "";
    if (general)
        snprintf(law, sizeof law, "; F = %g δ^%g by pow%s", K, P, damped ? ", viscous" : "");
    if (damped)
        snprintf(law + strlen(law), sizeof law - strlen(law), ", W = %.6e", dissipated);
    printf("%.3f ns per %sgrain-step (C -O3 -march=native%s; K = %.6e)\n",
           ns / ((double)steps * n * members), members > 1 ? "member-" : "", law, kinetic);
    return 0;
}
