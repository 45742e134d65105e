/* vg_stroke.h: the outputs of a stroke accumulated from its samples as a run writes them.
 *
 * Hand-written runtime, C99, libm only. A vg_stroke is the `sample_user` of a run whose `on_sample` is
 * vg_stroke_sample (vg_hybrid.h); it sees every sample once in order (a replaced last sample replaces
 * the one it saw), so it gives the numbers results/outputs.py computes from the kept samples:
 * the first and last sample's time, length, area and paint volume, whether a sample was in the hard
 * mode, and for the quality's stretches (results/outputs.py quality_cv) the paint volume at every
 * stretch edge s0 + i * delta (s0 the first contact-bound sample's length, edge 1 at s0 + bin, as
 * NumPy's arange), linearly interpolated in length between the contact-bound samples exactly as
 * np.interp does. vg_stroke_finish must be called once after the run.
 */
#ifndef VG_STROKE_H
#define VG_STROKE_H

#include "vg_hybrid.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    /* configuration (caller) */
    int i_len, i_area, i_vol;  /* state indices of the painted length, area and paint volume */
    unsigned contact_mask;     /* bit m set: mode m (< 32) is a contact mode */
    int hard_mode;             /* the mode whose samples set in_hard (< 0: none) */
    double bin;                /* stretch length (> 0) */
    int cap_edges;
    double *edge_vol;          /* [cap_edges]: paint volume at the stretch edges */
    /* results */
    long n;                    /* samples */
    double t_first, len_first, area_first, vol_first;
    double t_last, len_last, area_last, vol_last;
    int in_hard;
    long n_bounds;             /* finite contact-bound samples */
    double s0, s_end, vol_end; /* first and last of them: length, and the last one's volume */
    int n_edges;               /* edges resolved (the rest, at or past s_end, have vol_end) */
    int overflow;              /* more edges than cap_edges */
    int nonmonotonic;          /* a bound sample's length below the previous one's */
    /* state (internal) */
    int have_pending, pending_mode, have_prev, prev_mode, prev_bound;
    double pending[4], prev[4];     /* t, len, area, vol */
    double b_len, b_vol, delta;     /* the last bound point, the edge step */
    int states[3];                  /* i_len, i_area, i_vol: the run's sample_states (vg_stroke_attach) */
} vg_stroke;

/* The ABI of vg_stroke (as vg_abi of vg_hybrid.h: the struct, then its fields; a NULL name ends it). */
const vg_abi_entry *vg_stroke_abi(void);

/* Reset the results and the state (the configuration stays). */
void vg_stroke_reset(vg_stroke *s);
/* vg_stroke_reset, then s is the accumulator of the run of `out`: its on_sample and sample_user, and
 * its sample_states the three state entries it reads (used by a run with discard_samples). */
void vg_stroke_attach(vg_stroke *s, vg_output *out);
/* on_sample of vg_output: one sample (replace: it replaces the last one seen). */
void vg_stroke_sample(void *user, double t, const double *y, int mode, int replace);
/* After the run: the last sample taken into account. */
void vg_stroke_finish(vg_stroke *s);

#ifdef __cplusplus
}
#endif
#endif /* VG_STROKE_H */
