/* The generated C used alone: one arm kernel and one painting run, no Python.
 *
 *   make run            (builds vangogh_demo from generated/c and runtime/c, writes s2.txt, runs it)
 *
 * inputs (s2.txt, written by write_inputs.py from a preset): the arm's p (7 numbers), the painting
 * parameters P (n_p numbers), the initial state y0 (ny numbers), then t_max rtol atol dt_out h_max
 * event_tol, all SI, whitespace-separated. Prints the mass matrix at one configuration, the run's
 * status, its end time and its mode switches.
 */
#include <stdio.h>
#include <stdlib.h>

#include "vangogh_com2.h"
#include "vangogh_com2_painting.h"

static int read_doubles(FILE *f, double *x, int n) {
    for (int i = 0; i < n; i++)
        if (fscanf(f, "%lf", &x[i]) != 1) return 0;
    return 1;
}

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: %s INPUTS.txt (see write_inputs.py)\n", argv[0]);
        return 2;
    }
    FILE *f = fopen(argv[1], "r");
    if (!f) {
        perror(argv[1]);
        return 2;
    }
    int ny, n_obs, n_modes, n_p;
    vg_com2_painting_info(&ny, &n_obs, &n_modes, &n_p);
    double p_arm[7], opt_v[6];
    double *P = malloc(sizeof(double) * (size_t)n_p), *y0 = malloc(sizeof(double) * (size_t)ny);
    if (!P || !y0 || !read_doubles(f, p_arm, 7) || !read_doubles(f, P, n_p) || !read_doubles(f, y0, ny) ||
        !read_doubles(f, opt_v, 6)) {
        fprintf(stderr, "%s: expected 7 + %d + %d + 6 numbers\n", argv[1], n_p, ny);
        return 2;
    }
    fclose(f);

    /* an arm kernel: M(q), 2 x 2 row-major */
    const double q[2] = {-1.3, 0.5};
    double M[4];
    com2_mass_matrix(q, p_arm, M);
    printf("M %.17g %.17g %.17g %.17g\n", M[0], M[1], M[2], M[3]);

    /* a painting run: the caller owns the buffers */
    vg_options opt = {0};
    opt.t_max = opt_v[0];
    opt.rtol = opt_v[1];
    opt.atol = opt_v[2];
    opt.dt_out = opt_v[3];
    opt.h_max = opt_v[4];
    opt.event_tol = opt_v[5];
    opt.max_steps = 2000000;
    opt.max_zero_time_events = 20;
    const int cap_events = 1000;
    const int cap = (int)(opt.t_max / opt.dt_out) + 2 * cap_events + 16;
    vg_output out = {0};
    out.cap_samples = cap;
    out.rows = malloc(sizeof(double) * (size_t)cap * (size_t)(2 + ny + n_obs));
    out.cap_events = cap_events;
    out.ev_t = malloc(sizeof(double) * cap_events);
    out.ev_from = malloc(sizeof(int) * cap_events);
    out.ev_to = malloc(sizeof(int) * cap_events);
    out.ev_guard = malloc(sizeof(int) * cap_events);
    if (!out.rows || !out.ev_t || !out.ev_from || !out.ev_to || !out.ev_guard) {
        fprintf(stderr, "out of memory\n");
        return 1;
    }
    int status = vg_com2_painting_run(0.0, y0, 0, P, &opt, &out);
    printf("status %d final_mode %d t_end %.17g samples %d steps %ld\n", status, out.final_mode, out.t_end,
           out.n_samples, out.n_steps);
    for (int i = 0; i < out.n_events; i++)
        printf("event %.17g %s -> %d\n", out.ev_t[i], vg_com2_painting_system.modes[out.ev_from[i]].name,
               out.ev_to[i]);
    free(P);
    free(y0);
    free(out.rows);
    free(out.ev_t);
    free(out.ev_from);
    free(out.ev_to);
    free(out.ev_guard);
    return status <= VG_OK_TMAX ? 0 : 1;
}
