/* vgc_sil.c: software in the loop. The C controller library (generated/controller/<arm>/vgc.c) as a
 * sampled-input hook of the hybrid integrator (vg_output.hook, called every 1 / rate_hz seconds): it
 * reads the plant's joint angles from the state, quantises them to the encoder's resolution with a
 * seeded Gaussian measurement noise, calls vgc_step and writes the torques into the run's parameter
 * vector P (its tau1, tau2), where they hold until the next call (a zero-order hold); the plant's own
 * loops are off (the caller's P). One C call runs the whole stroke.
 *
 * Hand-written (not generated): compiled with vgc.c, whose header gives the layout's indices. The
 * struct is opaque to bindings (vgc_sil_size, vgc_sil_setup, vgc_sil_controller): nothing to mirror.
 * Uses libm's log, sqrt, cos for the noise (the controller library itself does not).
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "vgc.h"

typedef struct {
    vgc_state ctrl;
    double *P;            /* the plant's parameter vector, which the run reads at every kernel call */
    double resolution;    /* rad per count (0: exact angles) */
    double noise;         /* standard deviation (rad) */
    uint64_t rng;         /* splitmix64 state */
    int have_spare;
    double spare;
    int status;           /* the first non-OK, non-terminal return of vgc_step (0 = none) */
    double t_status;      /* its time */
    long calls;
    double q_measured[VGC_LINKS];
} vgc_sil;

long vgc_sil_size(void) { return (long)sizeof(vgc_sil); }

vgc_state *vgc_sil_controller(void *user) { return &((vgc_sil *)user)->ctrl; }
int vgc_sil_status(const void *user) { return ((const vgc_sil *)user)->status; }
double vgc_sil_status_time(const void *user) { return ((const vgc_sil *)user)->t_status; }
long vgc_sil_calls(const void *user) { return ((const vgc_sil *)user)->calls; }
/* the angles the last call measured (quantised, noisy), rad */
const double *vgc_sil_measured(const void *user) { return ((const vgc_sil *)user)->q_measured; }

static uint64_t splitmix64(uint64_t *x) {
    uint64_t z = (*x += UINT64_C(0x9E3779B97F4A7C15));
    z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
    return z ^ (z >> 31);
}

static double uniform01(uint64_t *x) { /* in (0, 1] */
    return ((double)(splitmix64(x) >> 11) + 1.0) * (1.0 / 9007199254740992.0);
}

static double gaussian(vgc_sil *s) { /* Box-Muller, both values used */
    double r, a;
    if (s->have_spare) {
        s->have_spare = 0;
        return s->spare;
    }
    r = sqrt(-2.0 * log(uniform01(&s->rng)));
    a = 6.28318530717958647692 * uniform01(&s->rng);
    s->spare = r * sin(a);
    s->have_spare = 1;
    return r * cos(a);
}

/* Set up the adaptor in user (vgc_sil_size() bytes, 8-aligned): the controller's vgc_init (its return
 * value), the encoder (counts per revolution, 0 = exact), the noise (rad), its seed, the plant's P. */
int vgc_sil_setup(void *user, const vgc_params *params, double counts, double noise_rad, double seed,
                  double *P) {
    vgc_sil *s = (vgc_sil *)user;
    s->P = P;
    s->resolution = counts > 0.0 ? 6.28318530717958647692 / counts : 0.0;
    s->noise = noise_rad;
    s->rng = (uint64_t)seed;
    s->have_spare = 0;
    s->spare = 0.0;
    s->status = 0;
    s->t_status = 0.0;
    s->calls = 0;
    return vgc_init(&s->ctrl, params);
}

/* The hook (vg_hook_fn): one controller period at time t with the plant's state y. */
int vgc_sil_hook(void *user, double t, const double *y, int mode) {
    vgc_sil *s = (vgc_sil *)user;
    double tau[VGC_LINKS];
    int i, st;
    (void)mode;
    for (i = 0; i < VGC_LINKS; ++i) {
        double q = y[VGC_Y_Q1 + i];
        if (s->noise > 0.0) q += s->noise * gaussian(s);
        if (s->resolution > 0.0) q = s->resolution * floor(q / s->resolution + 0.5);
        s->q_measured[i] = q;
    }
    st = vgc_step(&s->ctrl, s->q_measured, t, tau);
    s->calls += 1;
    if (st > 0) {
        if (s->status == 0) {
            s->status = st;
            s->t_status = t;
        }
        return st;
    }
    s->P[VGC_P_TAU1] = tau[0];
    s->P[VGC_P_TAU2] = tau[1];
    return 0;
}
