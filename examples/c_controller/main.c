/* The C controller library on its own, then in the loop with the compiled plant: no Python at run time.
 *
 *   make run      (builds vgc_demo from generated/controller/com2, generated/c and runtime/c, writes
 *                  s6.txt from the preset, runs it)
 *   ./vgc_demo s6.txt --time   also replays the stroke's measured angles through vgc_step alone, 20
 *                  times, timing every step (clock_gettime): its median and worst-case step time
 *
 * inputs (s6.txt, written by write_inputs.py, all SI): "params N" then N lines "name value" (every
 * vgc_params field, set through the library's own ABI table), "plant n_p P..." (the plant's parameter
 * vector, its loops off), "y0 ny y...", "sil counts noise_rad seed", "options t_max rtol atol dt_out
 * h_max event_tol". Prints the library's answers to bad input, then the stroke run with the controller
 * in the loop (one vg_hybrid_run: the SIL adaptor runtime/c/sil/vgc_sil.c is its hook).
 */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "vangogh_com2_painting.h"
#include "vgc.h"

/* the SIL adaptor (runtime/c/sil/vgc_sil.c) */
long vgc_sil_size(void);
int vgc_sil_setup(void *user, const vgc_params *params, double counts, double noise_rad, double seed, double *P);
int vgc_sil_hook(void *user, double t, const double *y, int mode);
vgc_state *vgc_sil_controller(void *user);
long vgc_sil_calls(const void *user);
const double *vgc_sil_measured(const void *user);

/* --time: the measured angles of every call, recorded by a hook around the adaptor's */
#define MAX_CALLS 200000
static double recorded[MAX_CALLS][VGC_LINKS];
static long n_recorded;

static int recording_hook(void *user, double t, const double *y, int mode) {
    int code = vgc_sil_hook(user, t, y, mode);
    if (n_recorded < MAX_CALLS) {
        memcpy(recorded[n_recorded], vgc_sil_measured(user), sizeof recorded[0]);
        n_recorded += 1;
    }
    return code;
}

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int by_value(const void *a, const void *b) {
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Replay the recorded angles through vgc_step, `repeats` times: per step the fastest of the repeats
   (what the step costs without the machine's interruptions); prints the median and the worst of those,
   and the worst single step seen at all. */
static void time_steps(const vgc_params *params, int repeats) {
    static double best[MAX_CALLS];
    static vgc_state s;
    double worst_any = 0.0, tau[VGC_LINKS];
    long k;
    int r;
    for (k = 0; k < n_recorded; ++k) best[k] = 1e9;
    for (r = 0; r < repeats; ++r) {
        vgc_init(&s, params);
        for (k = 0; k < n_recorded; ++k) {
            const double t0 = now_s();
            vgc_step(&s, recorded[k], (double)k / params->rate_hz, tau);
            const double dt = now_s() - t0;
            if (dt < best[k]) best[k] = dt;
            if (dt > worst_any) worst_any = dt;
        }
    }
    qsort(best, (size_t)n_recorded, sizeof best[0], by_value);
    printf("step_time steps %ld repeats %d median %.3e p99 %.3e worst %.3e worst_any %.3e\n", n_recorded, repeats,
           best[n_recorded / 2], best[(long)(0.99 * (double)(n_recorded - 1))], best[n_recorded - 1], worst_any);
}

static long field_offset(const char *name) {
    const vgc_abi_entry *e = vgc_abi();
    char want[96];
    snprintf(want, sizeof want, "vgc_params.%s", name);
    for (; e->name != NULL; ++e)
        if (strcmp(e->name, want) == 0) return e->value;
    return -1;
}

static int read_params(FILE *f, vgc_params *p) {
    int n, i;
    if (fscanf(f, " params %d", &n) != 1 || n != VGC_N_PARAMS) return 0;
    for (i = 0; i < n; ++i) {
        char name[64];
        double v;
        long off;
        if (fscanf(f, " %63s %lf", name, &v) != 2 || (off = field_offset(name)) < 0) return 0;
        memcpy((char *)p + off, &v, sizeof v);
    }
    return 1;
}

static int read_vector(FILE *f, const char *tag, double *x, int n) {
    char got[32];
    int m, i;
    if (fscanf(f, " %31s %d", got, &m) != 2 || strcmp(got, tag) != 0 || m != n) return 0;
    for (i = 0; i < n; ++i)
        if (fscanf(f, "%lf", &x[i]) != 1) return 0;
    return 1;
}

int main(int argc, char **argv) {
    static vgc_params params;
    static vgc_state s;
    double P[VGC_N_P], y0[VGC_NY], sil[3], opt_v[6], tau[VGC_LINKS];
    FILE *f;
    if (argc < 2 || argc > 3 || (argc == 3 && strcmp(argv[2], "--time") != 0)) {
        fprintf(stderr, "usage: %s INPUTS.txt [--time] (see write_inputs.py)\n", argv[0]);
        return 2;
    }
    if ((f = fopen(argv[1], "r")) == NULL) {
        perror(argv[1]);
        return 2;
    }
    if (!read_params(f, &params) || !read_vector(f, "plant", P, VGC_N_P) || !read_vector(f, "y0", y0, VGC_NY) ||
        !read_vector(f, "sil", sil, 3) || !read_vector(f, "options", opt_v, 6)) {
        fprintf(stderr, "%s: not the inputs write_inputs.py writes for this library\n", argv[1]);
        return 2;
    }
    fclose(f);

    /* bad input: a rate below the bound, a non-finite parameter, a non-finite angle, a late step */
    {
        vgc_params bad = params;
        double q[VGC_LINKS] = {y0[VGC_Y_Q1], y0[VGC_Y_Q2]};
        int code;
        bad.rate_hz = 50.0;
        code = vgc_init(&s, &bad);
        printf("bad rate: %d %s %s\n", code, vgc_param_name(s.bad_param), vgc_param_rule(s.bad_param));
        bad = params;
        bad.k1 = NAN;
        code = vgc_init(&s, &bad);
        printf("bad k1: %d %s %s\n", code, vgc_param_name(s.bad_param), vgc_param_rule(s.bad_param));
        if (vgc_init(&s, &params) != VGC_OK) return 1;
        code = vgc_step(&s, q, 0.0, tau);
        printf("first step: %d tau %.17g %.17g\n", code, tau[0], tau[1]);
        q[0] = NAN;
        printf("nan angle: %d steps %ld\n", vgc_step(&s, q, 1e-3, tau), s.steps);
        q[0] = y0[VGC_Y_Q1];
        printf("late step: %d steps %ld\n", vgc_step(&s, q, 5e-3, tau), s.steps);
    }

    /* the stroke, the controller in the loop */
    {
        vg_options opt;
        vg_output out;
        void *adaptor = malloc((size_t)vgc_sil_size());
        int status, code;
        memset(&opt, 0, sizeof opt);
        memset(&out, 0, sizeof out);
        opt.t_max = opt_v[0];
        opt.rtol = opt_v[1];
        opt.atol = opt_v[2];
        opt.dt_out = opt_v[3];
        opt.h_max = opt_v[4];
        opt.event_tol = opt_v[5];
        opt.max_steps = 2000000;
        opt.max_zero_time_events = 20;
        out.cap_samples = 1;
        out.rows = malloc(sizeof(double) * (2 + VGC_NY + VGC_N_OBS));
        out.discard_samples = 1;
        out.cap_events = 1000;
        out.ev_t = malloc(sizeof(double) * 1000);
        out.ev_from = malloc(sizeof(int) * 1000);
        out.ev_to = malloc(sizeof(int) * 1000);
        out.ev_guard = malloc(sizeof(int) * 1000);
        if (!adaptor || !out.rows || !out.ev_t || !out.ev_from || !out.ev_to || !out.ev_guard) return 1;
        code = vgc_sil_setup(adaptor, &params, sil[0], sil[1], sil[2], P);
        if (code != VGC_OK) {
            fprintf(stderr, "vgc_init: %d\n", code);
            return 1;
        }
        out.hook = argc == 3 ? recording_hook : vgc_sil_hook;
        out.hook_user = adaptor;
        out.hook_period = 1.0 / params.rate_hz;
        status = vg_com2_painting_run(0.0, y0, 0, P, &opt, &out);
        printf("status %d final_mode %d t_end %.17g s_len %.17g hook_calls %ld controller_steps %ld\n", status,
               out.final_mode, out.t_end, out.y_end[VGC_Y_S_LEN], out.n_hook_calls,
               vgc_sil_controller(adaptor)->steps);
        for (code = 0; code < out.n_events; ++code)
            printf("event %.17g %d -> %d\n", out.ev_t[code], out.ev_from[code], out.ev_to[code]);
        if (argc == 3) time_steps(&params, 20);
        free(adaptor);
        free(out.rows);
        free(out.ev_t);
        free(out.ev_from);
        free(out.ev_to);
        free(out.ev_guard);
        return status == VG_OK_TERMINAL ? 0 : 1;
    }
}
