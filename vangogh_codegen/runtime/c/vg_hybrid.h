/* vg_hybrid.h: a generic hybrid-automaton integrator (modes, flows, guards, resets).
 *
 * Hand-written runtime core of vangogh-codegen; the robot-specific kernels and the mode table are
 * generated. C99, depends on libm only.
 *
 * Every kernel has the flat ABI  void k(const double *y, const double *p, double *out)  (and the
 * optional observe_batch, the same at n points: see vg_mode).
 *
 * Integration: Dormand-Prince 5(4) with adaptive steps (mixed rtol/atol error norm, FSAL), its
 * 4th-order continuous extension as dense output, guards located on the dense output (sign change
 * from < 0 to >= 0, bracketed and refined to |dt| <= event_tol; the step is also checked at five
 * interior points theta = 1/5, 3/10, 11/20, 4/5, 8/9 so a guard that crosses and re-crosses within
 * one step is not missed), samples written at a fixed output interval and at every event (the
 * pre-event and post-event states). With a mode's flow_guards kernel, the guard values the stages
 * give at their abscissae (theta = 1/5, 3/10, 4/5, 8/9) and at both ends screen a step: all < 0 and
 * each guard's largest value hi and spread s over them with hi + 4 s < 0 (too far from 0 to cross in
 * between) -> no crossing; all < 0 otherwise -> one dense-output check at 11/20 decides; a value >= 0
 * -> the five interior values are recomputed on the dense output (where a crossing is located).
 *
 * Details of vg_hybrid.c that callers may rely on:
 * - Samples: t0 (after the mode's projection), every t0 + k dt_out strictly inside the run (dense
 *   output; in a mode with `project`, projected unless the step's own projection moved its end by
 *   less than 1e-3 error tolerances: the flow then keeps the state on the manifold, and the dense
 *   output is within the integration error of it), the pre-event and post-event state of every
 *   transition, and the final state (t_max exactly for VG_OK_TMAX; the last good state for
 *   VG_ERR_STEP / VG_ERR_NONFINITE). A sample equal to the one just written is not repeated: in a
 *   zero-time chain the post-event sample of one transition is the pre-event sample of the next, and
 *   the t0 sample is the pre-event sample of a transition at t0. Sample times never decrease.
 * - Terminal transition: the last sample is the pre-event state; y_end is the state after the reset.
 * - Mode entry (and t0): a guard already >= 0 fires at once, unless it is on zero (|g| <= 1e-12, or
 *   reached within 1000 event_tol at its current rate): then it must be < 0 once before it can fire
 *   (at t0 a guard on zero moving into its firing side fires at once; a guard on zero moving back or
 *   standing still fires again if it grows past 2|g| + 1e-12 first, so chattering ends in VG_ERR_ZENO
 *   instead of passing through the guard). A transition within 4 event_tol of the previous mode entry
 *   (t0 counts) is zero-time; more than max_zero_time_events consecutive ones -> VG_ERR_ZENO.
 * - NaN/Inf in a trial step shrinks the step (x0.2); 10 such in a row, or a step underflow caused by
 *   them -> VG_ERR_NONFINITE. NaN/Inf at an accepted state, in guards, resets or projections ->
 *   VG_ERR_NONFINITE at once. max_steps counts attempted steps (accepted + rejected); reaching it is
 *   VG_ERR_MAX_STEPS, a step size below the time's resolution after a rejected step VG_ERR_STEP, a full
 *   event buffer VG_ERR_EVENT_CAP.
 * - With out->hook (sampled inputs), steps end at every hook time t0 + k hook_period; samples, events
 *   and projections are as without it (see vg_output.hook).
 * - A full sample buffer calls out->grow (when set), which gives larger buffers, refuses (the run ends
 *   with VG_ERR_SAMPLE_CAP, the last sample being the last that fitted), or asks for a decimation: the
 *   grid samples t0 + j dt_out with an odd j are dropped (event samples, the first and the last stay),
 *   the interval doubles (out->dt_out_end) and the grid goes on. Without a callback: VG_ERR_CAPACITY.
 *   The run reads the buffer pointers again after every call, so they may move.
 * - VG_ERR_ARGS also for: event_tol <= 0, t_max < t0, max_steps < 1, max_zero_time_events < 0, a
 *   mode without flow (or without observe when n_obs > 0), n_guards > VG_MAX_GUARDS, a guard target
 *   >= n_modes, negative capacities, NULL buffers with a capacity > 0 (obs may be NULL when n_obs == 0).
 *   event_tol is floored at 1e-13 s.
 */
#ifndef VG_HYBRID_H
#define VG_HYBRID_H

#ifdef __cplusplus
extern "C" {
#endif

typedef void (*vg_kernel)(const double *y, const double *p, double *out);
/* A kernel at n points: point i reads ys + i * y_stride and writes outs + i * out_stride (p shared). */
typedef void (*vg_batch_kernel)(int n, const double *ys, int y_stride, const double *p, double *outs,
                                int out_stride);

/* Size limits of the integrator's stack work arrays (a larger system is rejected with VG_ERR_ARGS). */
#define VG_MAX_NY 64         /* state dimension (also the size of vg_output.y_end) */
#define VG_MAX_GUARDS 64     /* guards per mode */
#define VG_OBS_CHUNK 32      /* samples whose observables are computed in one go */

/* One guard of a mode: fires when value crosses from < 0 to >= 0. */
typedef struct {
    int target;          /* index of the next mode (>= 0), or a terminal code (< 0, see VG_TERMINAL_*) */
    vg_kernel reset;     /* optional: y_out = reset(y, p) applied at the transition (NULL = identity) */
} vg_guard;

typedef struct {
    const char *name;
    vg_kernel flow;      /* out[ny] = dy/dt */
    vg_kernel guards;    /* out[n_guards] = guard values */
    int n_guards;
    const vg_guard *guard_table;
    vg_kernel project;   /* optional: y_out = projection of y onto the mode's manifold, applied after
                            every accepted step and after entering the mode (NULL = none); the
                            next step starts from the flow at the projected state, re-evaluated
                            when the projection moved the state by more than 1e-3 error tolerances
                            (see Samples) */
    vg_kernel observe;   /* out[n_obs] = observables recorded with every sample */
    vg_kernel flow_guards; /* optional: out[ny + n_guards] = (dy/dt, guard values) in one call, the
                              same values as flow and guards (NULL = call them one by one). With it,
                              the stages of every step give the guards at their abscissae for free
                              and screen the interior guard checks (see vg_hybrid.c) */
    vg_batch_kernel observe_batch; /* optional: observe at n points, the same values as n calls (NULL
                                      = call observe point by point). Samples get their observables
                                      in chunks: during the run, a sample's state and time are written
                                      at once, its observables within VG_OBS_CHUNK samples and by the
                                      time the run returns */
} vg_mode;

typedef struct {
    int ny;              /* state dimension */
    int n_obs;           /* observables per sample */
    int n_modes;
    const vg_mode *modes;
} vg_system;

/* Terminal codes a guard can target (negative), also reported as the run's outcome. */
#define VG_TERMINAL_DRY (-1)
#define VG_TERMINAL_SINGULAR (-2)
#define VG_TERMINAL_USER (-3)

/* Status of a run. */
#define VG_OK_TERMINAL 0      /* a terminal guard fired */
#define VG_OK_TMAX 1          /* t_max reached */
#define VG_ERR_CAPACITY 2     /* sample buffer full and no grow callback (what fits is kept) */
#define VG_ERR_STEP 3         /* step size collapsed (underflow after rejected steps) */
#define VG_ERR_NONFINITE 4    /* NaN or Inf in the state or a kernel output */
#define VG_ERR_ZENO 5         /* too many transitions without time advancing */
#define VG_ERR_ARGS 6         /* invalid options */
#define VG_ERR_SAMPLE_CAP 7   /* the grow callback refused more samples (the caller's cap) */
#define VG_ERR_MAX_STEPS 8    /* max_steps attempted steps (accepted + rejected) taken */
#define VG_ERR_EVENT_CAP 9    /* the event buffer is full (cap_events transitions: chatter) */
#define VG_ERR_HOOK 10        /* the sampled-input hook asked to stop (see vg_output.hook) */

/* What a grow callback answers (see vg_output.grow). */
#define VG_GROW_OK 0          /* the buffers were replaced by larger ones (cap_samples raised) */
#define VG_GROW_DECIMATE 1    /* keep every other grid sample and double the sample interval */
#define VG_GROW_STOP 2        /* no more samples: the run ends with VG_ERR_SAMPLE_CAP */

typedef struct {
    double t_max;        /* end time (s) */
    double rtol, atol;   /* error tolerances */
    double h_init;       /* first step (<= 0: automatic) */
    double h_max;        /* largest step (<= 0: unlimited) */
    double dt_out;       /* sample interval (> 0) */
    double event_tol;    /* time tolerance of event location (s), e.g. 1e-12 */
    long max_steps;
    int max_zero_time_events;  /* Zeno guard, e.g. 20 */
} vg_options;

typedef struct vg_output vg_output;
/* Called when the sample buffer is full (n_samples == cap_samples): replace the buffers (t, y, obs, mode
 * or rows) by larger ones holding the same first n_samples samples and raise cap_samples (VG_GROW_OK),
 * or answer VG_GROW_DECIMATE / VG_GROW_STOP. Every sample has its observables when it is called. */
typedef int (*vg_grow_fn)(vg_output *out);
typedef void (*vg_sample_fn)(void *user, double t, const double *y, int mode, int replace);
/* A sampled-input hook (see vg_output.hook): 0 to go on, anything else ends the run (VG_ERR_HOOK). */
typedef int (*vg_hook_fn)(void *user, double t, const double *y, int mode);

struct vg_output {
    /* caller-allocated buffers and their capacities */
    int cap_samples;
    double *t;           /* [cap_samples] */
    double *y;           /* [cap_samples * ny] row-major */
    double *obs;         /* [cap_samples * n_obs] */
    int *mode;           /* [cap_samples] */
    int cap_events;
    double *ev_t;        /* [cap_events] */
    int *ev_from, *ev_to, *ev_guard;   /* [cap_events]: mode before, mode after (or terminal), guard index */
    /* filled by the run */
    int n_samples, n_events;
    int final_mode;      /* mode at the end, or the terminal code */
    long n_steps, n_rejected, n_flow_evals;
    double t_end;
    double y_end[VG_MAX_NY]; /* state at the end (ny <= VG_MAX_NY) */
    /* optional [cap_samples * (2 + ny + n_obs)]: when not NULL, each sample is written here as one
       row (t, mode, y[ny], obs[n_obs]) and t, y, obs, mode are not used (they may be NULL) */
    double *rows;
    /* optional: grows the sample buffer when it is full (NULL: the run ends with VG_ERR_CAPACITY) */
    vg_grow_fn grow;
    /* filled by the run: the sample interval at the end (dt_out, doubled by every decimation) and the
       number of decimations */
    double dt_out_end;
    int n_decimations;
    /* optional: called with every sample as it is written (its state, before its observables), in
       order; replace = 1 when it replaces the last one (a terminal reset); e.g. vg_stroke_sample */
    vg_sample_fn on_sample;
    void *sample_user;
    /* 1: samples are not kept, only passed to on_sample (t, y, mode, rows: one sample of scratch
       space, cap_samples >= 1 ignored beyond it; n_samples counts them; no observables computed) */
    int discard_samples;
    /* optional: sampled inputs (a digital controller, a feedforward schedule). hook(hook_user, t, y, mode)
       is called at t0 (before the first mode entry) and at every t0 + k hook_period (k = 1, 2, ...) the
       run reaches: steps end exactly there. It may change the run's parameter vector p in place (the
       caller owns it, e.g. through hook_user; the run reads p at every kernel call), so p is held
       constant between calls (zero-order hold). After a call the flow and the guards are evaluated
       again; a guard the call moved from < 0 to >= 0 fires at once (an event at the hook time). A
       sample's observables are those of the inputs held when it was taken (a sample at a hook time,
       like the t0 sample, gets the new ones). A
       non-zero return ends the run with VG_ERR_HOOK (y_end the state it was called with). NULL: none
       (hook_period is then ignored; with a hook it must be > 0) */
    double hook_period;
    vg_hook_fn hook;
    void *hook_user;
    long n_hook_calls;   /* filled by the run: calls of hook */
    /* optional, with discard_samples: the only state entries on_sample reads (n_sample_states of
       them, each in [0, ny)); the other entries of the states it is given are not computed (nor the
       dense output's coefficients they need, unless an event or a guard check needs them). 0: all
       entries (and nothing else changes: the values computed are those of a run without it) */
    int n_sample_states;
    const int *sample_states;
};

/* The ABI, for bindings to check theirs against (runtime/hybrid_ctypes.py does at load): one entry per
 * struct (value 0, size its sizeof), per struct field, named "struct.field" (value its offsetof, size
 * its sizeof), and per constant (VG_MAX_NY, VG_MAX_GUARDS, the terminal and status codes: value the
 * constant, size 0); the table ends with a NULL name. */
typedef struct {
    const char *name;
    long value, size;
} vg_abi_entry;

const vg_abi_entry *vg_abi(void);

/* Integrate from (t0, y0) in mode0 until a terminal guard fires, t_max is reached, or an error.
 * Returns the status (VG_OK_* or VG_ERR_*). Whatever was computed before an error stays in out. */
int vg_hybrid_run(const vg_system *sys, double t0, const double *y0, int mode0, const double *p,
                  const vg_options *opt, vg_output *out);

#ifdef __cplusplus
}
#endif
#endif /* VG_HYBRID_H */
