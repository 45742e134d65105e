/* vg_hybrid.c: the generic hybrid-automaton integrator declared in vg_hybrid.h.
 *
 * Dormand-Prince 5(4) (FSAL, adaptive step, mixed rtol/atol RMS error norm), Hairer's 4th-order
 * continuous extension as dense output (samples and event location), guards checked at the step end
 * and at N_INTERIOR interior points (screened by the stages' own guard values when the mode has a
 * flow_guards kernel), crossings refined with the Illinois method.
 * C99, libm only, no allocation: every work array is on the stack (ny <= VG_MAX_NY,
 * n_guards <= VG_MAX_GUARDS).
 */
#include "vg_hybrid.h"

#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#define N_INTERIOR 5                /* interior guard checks per step, at THETA[] */
#define GUARD_ZERO_ABS 1e-12        /* |g| at or below this counts as "on the guard" at mode entry */
#define GUARD_ZERO_TIME 1000.0      /* ... and so does g <= |dg/dt| * GUARD_ZERO_TIME * event_tol */
#define EVENT_TOL_FLOOR 1e-13       /* absolute floor of the event time tolerance (s) */
#define MAX_NONFINITE_REJECTS 10    /* consecutive trial steps with NaN/Inf before giving up */
#define PROJECT_REEVAL 1e-3          /* re-evaluate the flow after a projection that moved y by more
                                       than this many error tolerances (atol + rtol |y|) */
#define SAFETY 0.9
#define FAC_MIN 0.2
#define FAC_MAX 5.0

/* Interior guard checks: the abscissae of stages 2-5 and one point in the gap between them. With a
 * flow_guards kernel the stages' values screen the step (SCREEN_DENSE is evaluated on the dense output
 * to cover the gap); the located crossing always comes from the dense output. */
static const double THETA[N_INTERIOR] = {1.0 / 5.0, 3.0 / 10.0, 11.0 / 20.0, 4.0 / 5.0, 8.0 / 9.0};
#define SCREEN_DENSE 3              /* index into gs[] of THETA[2] = 11/20 */
/* Compiled with -DVG_CHECK_EVERY_STEP, every step recomputes its interior guard values on the dense
 * output (no screening): slower, and it must give the same run bit for bit (a test checks it). */
#ifdef VG_CHECK_EVERY_STEP
#define CHECK_EVERY_STEP 1
#else
#define CHECK_EVERY_STEP 0
#endif
#define FAR_MARGIN 4.0              /* a guard whose largest screened value hi and spread hi - lo give
                                       hi + FAR_MARGIN (hi - lo) < 0 is too far from 0 to cross between */

/* Dormand-Prince 5(4) tableau */
static const double C_A21 = 1.0 / 5.0;
static const double C_A31 = 3.0 / 40.0, C_A32 = 9.0 / 40.0;
static const double C_A41 = 44.0 / 45.0, C_A42 = -56.0 / 15.0, C_A43 = 32.0 / 9.0;
static const double C_A51 = 19372.0 / 6561.0, C_A52 = -25360.0 / 2187.0, C_A53 = 64448.0 / 6561.0,
                    C_A54 = -212.0 / 729.0;
static const double C_A61 = 9017.0 / 3168.0, C_A62 = -355.0 / 33.0, C_A63 = 46732.0 / 5247.0,
                    C_A64 = 49.0 / 176.0, C_A65 = -5103.0 / 18656.0;
static const double C_A71 = 35.0 / 384.0, C_A73 = 500.0 / 1113.0, C_A74 = 125.0 / 192.0,
                    C_A75 = -2187.0 / 6784.0, C_A76 = 11.0 / 84.0;
/* error estimate: b5 - b4 */
static const double C_E1 = 71.0 / 57600.0, C_E3 = -71.0 / 16695.0, C_E4 = 71.0 / 1920.0,
                    C_E5 = -17253.0 / 339200.0, C_E6 = 22.0 / 525.0, C_E7 = -1.0 / 40.0;
/* dense output (Hairer, Norsett & Wanner; dopri5 CONTD5) */
static const double C_D1 = -12715105075.0 / 11282082432.0, C_D3 = 87487479700.0 / 32700410799.0,
                    C_D4 = -10690763975.0 / 1880347072.0, C_D5 = 701980252875.0 / 199316789632.0,
                    C_D6 = -1453857185.0 / 822651844.0, C_D7 = 69997945.0 / 29380423.0;

typedef struct {
    const vg_system *sys;
    const double *p;
    const vg_options *opt;
    vg_output *out;
    int ny;
    double t0;
    long grid_k;      /* index of the next output grid time t0 + grid_k * dt_out */
    double dt_out;    /* the sample interval (opt->dt_out, doubled by every decimation) */
    int full_status;  /* what a full sample buffer ends the run with (VG_ERR_CAPACITY / _SAMPLE_CAP) */
    int replacing;    /* the sample being written replaces the last one (for on_sample) */
    int cur_sampled;  /* the last sample written is exactly the current (t, y, mode) */
    int obs_done;     /* samples [0, obs_done) have their observables */
    double ev_tol;    /* effective event time tolerance */
    int lazy;         /* discard_samples with sample_states: the samples need only sel[0..n_sel) and the
                         dense output is completed on demand (ensure_dense) */
    int n_sel;
    const int *sel;
    double *ys_scratch; /* ... and where their samples' states are written (the buffer's one row) */
} vg_ctx;

typedef struct {
    double t, h;
    double r1[VG_MAX_NY], r2[VG_MAX_NY], r3[VG_MAX_NY], r4[VG_MAX_NY], r5[VG_MAX_NY];
} vg_dense;

/* All of v finite? v - v is a zero (+0, or -0 when rounding downwards) for a finite v and NaN for Inf
 * or NaN: the OR of their bits without the sign bit is 0 exactly when every entry is finite.
 * Branch-free, and it vectorises on plain SSE2 (a test of the exponent bits needs a 64-bit compare
 * it lacks): this runs on every stage. */
static int finite_vec(const double *v, int n)
{
    uint64_t bad = 0;
    int i;
    for (i = 0; i < n; ++i) {
        const double z = v[i] - v[i];
        uint64_t bits;
        memcpy(&bits, &z, sizeof bits);
        bad |= bits << 1;
    }
    return !bad;
}

static double max2(double a, double b) { return a > b ? a : b; }
static double min2(double a, double b) { return a < b ? a : b; }

static int call_flow(vg_ctx *c, const vg_mode *m, const double *y, double *f)
{
    c->out->n_flow_evals++;
    m->flow(y, c->p, f);
    return finite_vec(f, c->ny);
}

static int call_guards(vg_ctx *c, const vg_mode *m, const double *y, double *g)
{
    if (m->n_guards <= 0) return 1;
    m->guards(y, c->p, g);
    return finite_vec(g, m->n_guards);
}

/* A Runge-Kutta stage: f[0..ny) = flow, and with a flow_guards kernel f[ny..ny+n_guards) = guards
 * (f must hold VG_MAX_NY + VG_MAX_GUARDS values). Unchecked: the stepper tests a trial step at once. */
static void stage(vg_ctx *c, const vg_mode *m, const double *y, double *f)
{
    c->out->n_flow_evals++;
    if (m->flow_guards)
        m->flow_guards(y, c->p, f);
    else
        m->flow(y, c->p, f);
}

/* stage() and its finiteness test */
static int call_stage(vg_ctx *c, const vg_mode *m, const double *y, double *f)
{
    stage(c, m, y, f);
    return finite_vec(f, c->ny + (m->flow_guards ? m->n_guards : 0));
}

/* A stage that also needs the guards: g[] = guards at y (free with a flow_guards kernel). */
static int call_stage_guards(vg_ctx *c, const vg_mode *m, const double *y, double *f, double *g)
{
    if (!call_stage(c, m, y, f)) return 0;
    if (m->flow_guards) {
        memcpy(g, f + c->ny, (size_t)m->n_guards * sizeof(double));
        return 1;
    }
    return call_guards(c, m, y, g);
}

/* yout = k(yin) (yout may be yin); returns 0, leaving yout as it was, on a nonfinite result. */
static int apply_map(vg_ctx *c, vg_kernel k, const double *yin, double *yout)
{
    double tmp[VG_MAX_NY];
    k(yin, c->p, tmp);
    if (!finite_vec(tmp, c->ny)) return 0;
    memcpy(yout, tmp, (size_t)c->ny * sizeof(double));
    return 1;
}

/* yout = project(yin) (or a copy without a projection); returns 0 on a nonfinite result. */
static int call_project(vg_ctx *c, const vg_mode *m, const double *yin, double *yout)
{
    if (m->project) return apply_map(c, m->project, yin, yout);
    if (yout != yin) memcpy(yout, yin, (size_t)c->ny * sizeof(double));
    return 1;
}

static void dense_eval(const vg_dense *d, int ny, double tau, double *y)
{
    const double th = (tau - d->t) / d->h, th1 = 1.0 - th;
    int i;
    for (i = 0; i < ny; ++i)
        y[i] = d->r1[i] + th * (d->r2[i] + th1 * (d->r3[i] + th * (d->r4[i] + th1 * d->r5[i])));
}

/* dense_eval of the entries sel[0..n) only (the same value each) */
static void dense_eval_sel(const vg_dense *d, const int *sel, int n, double tau, double *y)
{
    const double th = (tau - d->t) / d->h, th1 = 1.0 - th;
    int j;
    for (j = 0; j < n; ++j) {
        const int i = sel[j];
        y[i] = d->r1[i] + th * (d->r2[i] + th1 * (d->r3[i] + th * (d->r4[i] + th1 * d->r5[i])));
    }
}

/* The observables of samples [obs_done, n_samples), by runs of one mode through its batch kernel. */
static void observe_pending(vg_ctx *c)
{
    vg_output *o = c->out;
    const int ny = c->ny, nobs = c->sys->n_obs, w = 2 + ny + nobs;
    if (o->discard_samples) { /* nothing kept, nothing to observe */
        c->obs_done = o->n_samples;
        return;
    }
    while (c->obs_done < o->n_samples) {
        const int k0 = c->obs_done;
        const int mode = o->rows ? (int)o->rows[(size_t)k0 * w + 1] : o->mode[k0];
        const vg_mode *m = &c->sys->modes[mode];
        const double *ys;
        double *os;
        int k1 = k0 + 1, ystride, ostride, k;
        if (o->rows) {
            while (k1 < o->n_samples && (int)o->rows[(size_t)k1 * w + 1] == mode) k1++;
            ys = o->rows + (size_t)k0 * w + 2;
            os = o->rows + (size_t)k0 * w + 2 + ny;
            ystride = ostride = w;
        } else {
            while (k1 < o->n_samples && o->mode[k1] == mode) k1++;
            ys = o->y + (size_t)k0 * ny;
            os = o->obs + (size_t)k0 * nobs;
            ystride = ny;
            ostride = nobs;
        }
        if (nobs > 0) {
            if (m->observe_batch)
                m->observe_batch(k1 - k0, ys, ystride, c->p, os, ostride);
            else
                for (k = 0; k < k1 - k0; ++k) m->observe(ys + (size_t)k * ystride, c->p, os + (size_t)k * ostride);
        }
        c->obs_done = k1;
    }
}

/* The observables of the pending samples before time t (those at t wait: a hook about to change p at t
 * gives them its new inputs, as the t0 sample gets the first ones). */
static void observe_before(vg_ctx *c, double t)
{
    vg_output *o = c->out;
    const int n = o->n_samples, w = 2 + c->ny + c->sys->n_obs;
    int keep = n;
    if (o->discard_samples) {
        observe_pending(c);
        return;
    }
    while (keep > c->obs_done && (o->rows ? o->rows[(size_t)(keep - 1) * w] : o->t[keep - 1]) >= t) keep--;
    o->n_samples = keep;
    observe_pending(c);
    o->n_samples = n;
}

/* Sample `from` moved to index `to` (< from) of the buffers. */
static void move_sample(vg_ctx *c, int from, int to)
{
    vg_output *o = c->out;
    const int ny = c->ny, nobs = c->sys->n_obs;
    if (o->rows) {
        const size_t w = (size_t)(2 + ny + nobs);
        memcpy(o->rows + (size_t)to * w, o->rows + (size_t)from * w, w * sizeof(double));
        return;
    }
    o->t[to] = o->t[from];
    o->mode[to] = o->mode[from];
    memcpy(o->y + (size_t)to * ny, o->y + (size_t)from * ny, (size_t)ny * sizeof(double));
    if (nobs > 0) memcpy(o->obs + (size_t)to * nobs, o->obs + (size_t)from * nobs, (size_t)nobs * sizeof(double));
}

static double sample_time(const vg_output *o, int k, int w)
{
    return o->rows ? o->rows[(size_t)k * w] : o->t[k];
}

/* Decimation: the grid samples t0 + j dt_out with an odd j are dropped (every other sample; event
 * samples, the first and the last sample stay), the interval doubles and the grid goes on at the next
 * even j. Every sample must have its observables (observe_pending). */
static void decimate(vg_ctx *c)
{
    vg_output *o = c->out;
    const int n = o->n_samples, w = 2 + c->ny + c->sys->n_obs;
    const double dt = c->dt_out;
    int k, kept = 0;
    for (k = 0; k < n; ++k) {
        const double t = sample_time(o, k, w);
        const double jf = floor((t - c->t0) / dt + 0.5);
        const int on_grid = jf >= 1.0 && t == c->t0 + jf * dt;
        if (k == 0 || k == n - 1 || !on_grid || fmod(jf, 2.0) == 0.0) {
            if (kept != k) move_sample(c, k, kept);
            kept++;
        }
    }
    o->n_samples = kept;
    c->obs_done = kept;
    c->dt_out = 2.0 * dt;
    c->grid_k = (c->grid_k + 1) / 2;
    o->dt_out_end = c->dt_out;
    o->n_decimations++;
}

/* Room for one more sample in a full buffer: through the grow callback (a larger buffer, or a
 * decimation); 0 when there is none (c->full_status says why). */
static int make_room(vg_ctx *c)
{
    vg_output *o = c->out;
    int rc;
    if (!o->grow) return 0;
    observe_pending(c);
    rc = o->grow(o);
    if (rc == VG_GROW_DECIMATE) decimate(c);
    else if (rc != VG_GROW_OK) rc = VG_GROW_STOP;
    if (rc == VG_GROW_STOP || o->n_samples >= o->cap_samples) {
        c->full_status = VG_ERR_SAMPLE_CAP;
        return 0;
    }
    return 1;
}

/* The next sample's state slot, its time and mode written (NULL when the buffer is full); the sample
 * counts once commit_sample() is called, so a slot whose state fails is simply not committed. */
static double *sample_slot(vg_ctx *c, double t, int mode)
{
    vg_output *o = c->out;
    const int ny = c->ny;
    size_t k;
    if (o->discard_samples) {
        k = 0;
    } else {
        if (o->n_samples >= o->cap_samples && !make_room(c)) return NULL;
        k = (size_t)o->n_samples;
    }
    if (o->rows) { /* one row per sample: t, mode, y, observables */
        double *row = o->rows + k * (size_t)(2 + ny + c->sys->n_obs);
        row[0] = t;
        row[1] = (double)mode;
        return row + 2;
    }
    o->t[k] = t;
    o->mode[k] = mode;
    return o->y + k * (size_t)ny;
}

/* Count the sample in its slot; its observables follow in chunks (observe_pending). */
static void commit_sample(vg_ctx *c)
{
    vg_output *o = c->out;
    if (o->on_sample) {
        const size_t k = o->discard_samples ? 0 : (size_t)o->n_samples;
        if (o->rows) {
            const double *row = o->rows + k * (size_t)(2 + c->ny + c->sys->n_obs);
            o->on_sample(o->sample_user, row[0], row + 2, (int)row[1], c->replacing);
        } else {
            o->on_sample(o->sample_user, o->t[k], o->y + k * (size_t)c->ny, o->mode[k], c->replacing);
        }
        c->replacing = 0;
    }
    o->n_samples++;
    if (o->n_samples - c->obs_done >= VG_OBS_CHUNK) observe_pending(c);
}

static int record_sample(vg_ctx *c, double t, const double *y, int mode)
{
    double *slot = sample_slot(c, t, mode);
    if (!slot) return c->full_status;
    memcpy(slot, y, (size_t)c->ny * sizeof(double));
    commit_sample(c);
    return 0;
}

static int record_event(vg_ctx *c, double t, int from, int to, int guard)
{
    vg_output *o = c->out;
    int k;
    if (o->n_events >= o->cap_events) return VG_ERR_EVENT_CAP;
    k = o->n_events;
    o->ev_t[k] = t;
    o->ev_from[k] = from;
    o->ev_to[k] = to;
    o->ev_guard[k] = guard;
    o->n_events++;
    return 0;
}

static void set_end(vg_ctx *c, double t, const double *y, int mode)
{
    c->out->t_end = t;
    memcpy(c->out->y_end, y, (size_t)c->ny * sizeof(double));
    c->out->final_mode = mode;
}

/* End the run with status `status` in state (t, y, mode), first writing it as the last sample when it
 * is finite and not yet written (a full buffer then turns VG_OK_TMAX into its full_status). */
static int finish(vg_ctx *c, int status, double t, const double *y, int mode)
{
    set_end(c, t, y, mode);
    if (!c->cur_sampled && finite_vec(y, c->ny)) {
        if (record_sample(c, t, y, mode) != 0) {
            if (status == VG_OK_TMAX) status = c->full_status;
        } else {
            c->cur_sampled = 1;
        }
    }
    return status;
}

/* Step-size factor SAFETY err^(-1/5) for the error norm err, clamped to [FAC_MIN, fac_max]. */
static double step_factor(double err, double fac_max)
{
    double fac = (err > 0.0) ? SAFETY * pow(err, -0.2) : FAC_MAX;
    if (fac < FAC_MIN) fac = FAC_MIN;
    if (fac > fac_max) fac = fac_max;
    return fac;
}

static double hmin_at(const vg_ctx *c, double t)
{
    double s = fmax(fabs(t), fmax(fabs(c->t0), fabs(c->opt->t_max)));
    return 16.0 * DBL_EPSILON * (s > 0.0 ? s : 1.0);
}

/* Starting step (Hairer's HINIT for order 5); one flow evaluation. */
static double initial_step(vg_ctx *c, const vg_mode *m, double t, const double *y, const double *f)
{
    const vg_options *o = c->opt;
    const int ny = c->ny;
    double hmax = o->t_max - t, dnf = 0.0, dny = 0.0, der2 = 0.0, der12, h, h1;
    double y1[VG_MAX_NY], f1[VG_MAX_NY];
    int i;
    if (o->h_max > 0.0 && o->h_max < hmax) hmax = o->h_max;
    if (!(hmax > 0.0)) hmax = hmin_at(c, t);
    for (i = 0; i < ny; ++i) {
        double sk = o->atol + o->rtol * fabs(y[i]);
        dnf += (f[i] / sk) * (f[i] / sk);
        dny += (y[i] / sk) * (y[i] / sk);
    }
    h = (dnf <= 1e-10 || dny <= 1e-10) ? 1e-6 : 0.01 * sqrt(dny / dnf);
    if (h > hmax) h = hmax;
    for (i = 0; i < ny; ++i) y1[i] = y[i] + h * f[i];
    if (!call_flow(c, m, y1, f1)) return fmax(h * 1e-3, hmin_at(c, t) * 16.0);
    for (i = 0; i < ny; ++i) {
        double sk = o->atol + o->rtol * fabs(y[i]);
        der2 += ((f1[i] - f[i]) / sk) * ((f1[i] - f[i]) / sk);
    }
    der2 = sqrt(der2) / h;
    der12 = fmax(der2, sqrt(dnf));
    h1 = (der12 <= 1e-15) ? fmax(1e-6, h * 1e-3) : pow(0.01 / der12, 0.2);
    h = fmin(100.0 * h, h1);
    if (h > hmax) h = hmax;
    return h;
}

/* Guards at mode entry. Returns the index of the first guard that fires at once, or -1, and sets the
 * firing thresholds thr[] (a guard fires when g - thr goes from < 0 to >= 0; thr drops to 0 as soon
 * as g has been < 0).
 *
 * A guard with g >= 0 fires at once unless it is "on zero": g <= GUARD_ZERO_ABS, or g small enough to
 * be left within GUARD_ZERO_TIME event tolerances at its current rate dg/dt (the overshoot of a located
 * event). A guard on zero
 *  - fires at once at t0 (`initial`) if it is moving into the firing side (nothing was just crossed);
 *  - otherwise, if it is clearly moving into the firing side (the crossing that just happened), is
 *    disarmed until it has been < 0 (thr = 0: the crossing test needs a negative value first);
 *  - otherwise (moving back, as after a bounce, or standing still) is disarmed with a small hysteresis
 *    thr = 2 g + GUARD_ZERO_ABS: if it turns round and grows before having been < 0, it fires again
 *    instead of being passed through silently (chattering then ends as VG_ERR_ZENO). */
static int entry_guards(vg_ctx *c, const vg_mode *m, const double *y, const double *f, const double *g,
                        int initial, double *thr)
{
    const int ng = m->n_guards, ny = c->ny;
    double gdot[VG_MAX_GUARDS];
    int i, any = 0, fire = -1;
    for (i = 0; i < ng; ++i) {
        gdot[i] = 0.0;
        thr[i] = 0.0;
        if (g[i] >= 0.0) any = 1;
    }
    if (!any) return -1;
    {
        /* directional derivative of the guards along the flow (one extra guard evaluation) */
        double fn = 0.0, yn = 0.0;
        for (i = 0; i < ny; ++i) {
            fn = fmax(fn, fabs(f[i]));
            yn = fmax(yn, fabs(y[i]));
        }
        if (fn > 0.0) {
            double yp[VG_MAX_NY], gp[VG_MAX_GUARDS];
            const double dl = sqrt(DBL_EPSILON) * (1.0 + yn) / fn;
            for (i = 0; i < ny; ++i) yp[i] = y[i] + dl * f[i];
            m->guards(yp, c->p, gp);
            for (i = 0; i < ng; ++i) {
                gdot[i] = (gp[i] - g[i]) / dl;
                if (!isfinite(gdot[i])) gdot[i] = 0.0;
            }
        }
    }
    for (i = 0; i < ng; ++i) {
        const double tz = GUARD_ZERO_TIME * c->ev_tol;
        int on_zero;
        if (g[i] < 0.0) continue;
        on_zero = g[i] <= GUARD_ZERO_ABS || g[i] <= fabs(gdot[i]) * tz;
        if (!on_zero || (initial && gdot[i] > 0.0)) {
            if (fire < 0) fire = i;
        } else if (!(gdot[i] * tz > GUARD_ZERO_ABS)) {
            thr[i] = 2.0 * g[i] + GUARD_ZERO_ABS;
        }
    }
    return fire;
}

/* Illinois on the dense output (projected onto the mode's manifold when it has one) for g[gi] - thr:
 * < 0 at a (fa), >= 0 at b (fb); returns the located b (>= 0 there, b - a <= event tolerance) in
 * *t_out. Returns 0, or VG_ERR_NONFINITE. */
static int locate(vg_ctx *c, const vg_mode *m, const vg_dense *d, int gi, double thr, double a, double fa,
                  double b, double fb, double *t_out)
{
    double y[VG_MAX_NY], g[VG_MAX_GUARDS];
    const double tol = fmax(c->ev_tol, 8.0 * DBL_EPSILON * fmax(fabs(a), fabs(b)));
    int side = 0, it;
    for (it = 0; it < 300 && b - a > tol; ++it) {
        const double w = b - a;
        double x = b - fb * w / (fb - fa), fx;
        if (!(x > a && x < b)) x = a + 0.5 * w;
        if (x - a < 0.5 * tol) x = a + 0.5 * tol;
        if (b - x < 0.5 * tol) x = b - 0.5 * tol;
        if (it % 8 == 7) x = a + 0.5 * w;  /* an occasional bisection bounds the worst case */
        dense_eval(d, c->ny, x, y);
        if (!call_project(c, m, y, y) || !call_guards(c, m, y, g)) return VG_ERR_NONFINITE;
        fx = g[gi] - thr;
        if (fx >= 0.0) {
            b = x;
            fb = fx;
            if (side == 1) fa *= 0.5;
            side = 1;
            if (fx == 0.0) break;
        } else {
            a = x;
            fa = fx;
            if (side == -1) fb *= 0.5;
            side = -1;
        }
    }
    *t_out = b;
    return 0;
}

/* Write the grid samples t0 + k dt_out that lie in (d->t, limit) (limit included when `inclusive`)
 * and below t_max (t_max itself gets the final sample), projected when `project`. *at_end is set when
 * a sample fell exactly on tend, the step end, whose state yend is used as is. Returns 0,
 * a full buffer's status or VG_ERR_NONFINITE. */
static int emit_grid(vg_ctx *c, const vg_mode *m, int mode, const vg_dense *d, double tend,
                     const double *yend, double limit, int inclusive, int project, int *at_end)
{
    const double stop = c->opt->t_max - 1e-9 * c->dt_out;
    *at_end = 0;
    for (;;) {
        const double tk = c->t0 + (double)c->grid_k * c->dt_out;
        if (tk >= stop) break;
        if (inclusive ? tk > limit : tk >= limit) break;
        if (!c->out->discard_samples && c->out->n_samples >= c->out->cap_samples) { /* full: grow */
            if (!make_room(c)) return c->full_status;  /* (or decimate) first, then the grid time again */
            continue;
        }
        if (tk == tend) {
            int rc = record_sample(c, tk, yend, mode);
            if (rc != 0) return rc;
            *at_end = 1;
        } else if (c->lazy && !project) {
            /* nothing kept: the samples' entries of the dense output straight to on_sample (what
             * sample_slot and commit_sample do for a kept sample, less its buffer's row; a
             * projected sample needs every entry: ensure_dense made them) */
            vg_output *o = c->out;
            dense_eval_sel(d, c->sel, c->n_sel, tk, c->ys_scratch);
            if (o->on_sample) {
                o->on_sample(o->sample_user, tk, c->ys_scratch, mode, c->replacing);
                c->replacing = 0;
            }
            o->n_samples++;
            c->obs_done = o->n_samples;  /* (nothing to observe) */
        } else { /* the dense output straight into the sample's slot */
            double *ys = sample_slot(c, tk, mode);
            if (!ys) return c->full_status;
            dense_eval(d, c->ny, tk, ys);
            if (project && !call_project(c, m, ys, ys)) return VG_ERR_NONFINITE;
            commit_sample(c);
        }
        c->grid_k++;
    }
    return 0;
}

static int check_args(const vg_system *sys, double t0, const double *y0, int mode0, const vg_options *opt,
                      const vg_output *out)
{
    int i, j;
    if (!sys || !y0 || !opt || !out) return 0;
    if (sys->ny < 1 || sys->ny > VG_MAX_NY || sys->n_obs < 0 || sys->n_modes < 1 || !sys->modes) return 0;
    if (mode0 < 0 || mode0 >= sys->n_modes) return 0;
    for (i = 0; i < sys->n_modes; ++i) {
        const vg_mode *m = &sys->modes[i];
        if (!m->flow) return 0;
        if (m->n_guards < 0 || m->n_guards > VG_MAX_GUARDS) return 0;
        if (m->n_guards > 0 && (!m->guards || !m->guard_table)) return 0;
        if (sys->n_obs > 0 && !m->observe) return 0;
        for (j = 0; j < m->n_guards; ++j)
            if (m->guard_table[j].target >= sys->n_modes) return 0;
    }
    if (!isfinite(t0) || !isfinite(opt->t_max) || opt->t_max < t0) return 0;
    if (!(opt->rtol > 0.0) || !(opt->atol > 0.0) || !isfinite(opt->rtol) || !isfinite(opt->atol)) return 0;
    if (!(opt->dt_out > 0.0) || !isfinite(opt->dt_out)) return 0;
    if (!(opt->event_tol > 0.0) || !isfinite(opt->event_tol)) return 0;
    if (isnan(opt->h_init) || isnan(opt->h_max)) return 0;
    if (opt->max_steps < 1 || opt->max_zero_time_events < 0) return 0;
    if (out->cap_samples < 0 || out->cap_events < 0) return 0;
    if (out->discard_samples && out->cap_samples < 1) return 0;
    if (out->cap_samples > 0 && !out->rows && (!out->t || !out->y || !out->mode || (sys->n_obs > 0 && !out->obs)))
        return 0;
    if (out->cap_events > 0 && (!out->ev_t || !out->ev_from || !out->ev_to || !out->ev_guard)) return 0;
    if (out->hook && !(out->hook_period > 0.0 && isfinite(out->hook_period))) return 0;
    if (out->n_sample_states < 0 || out->n_sample_states > sys->ny || (out->n_sample_states > 0 && !out->sample_states))
        return 0;
    for (i = 0; i < out->n_sample_states; ++i)
        if (out->sample_states[i] < 0 || out->sample_states[i] >= sys->ny) return 0;
    return 1;
}

/* A transition at te through guard gi of *mode, from the pre-event state y (reset in place).
 * Returns -1 to go on in the new mode, else the final status. */
static int transition(vg_ctx *c, double te, double *y, int *mode, int gi, double *t_entry, int *n_zero)
{
    const vg_guard *gd = &c->sys->modes[*mode].guard_table[gi];
    if (te - *t_entry <= 4.0 * c->ev_tol) {
        if (++*n_zero > c->opt->max_zero_time_events) {
            set_end(c, te, y, *mode);
            return VG_ERR_ZENO;
        }
    } else {
        *n_zero = 0;
    }
    int recorded_here = 0, rc;
    if (!c->cur_sampled) {
        if ((rc = record_sample(c, te, y, *mode)) != 0) {
            set_end(c, te, y, *mode);
            return rc;
        }
        recorded_here = 1;
    }
    c->cur_sampled = 1;
    if ((rc = record_event(c, te, *mode, gd->target, gi)) != 0) {
        set_end(c, te, y, *mode);
        return rc;
    }
    if (gd->reset && !apply_map(c, gd->reset, y, y)) {
        set_end(c, te, y, *mode);
        return VG_ERR_NONFINITE;
    }
    c->cur_sampled = 0;
    if (gd->target < 0) {
        /* a terminal reset (e.g. the dry brush's V = 0) replaces the final sample: the run's last
           recorded state is the one it ends in */
        if (gd->reset && recorded_here) {
            c->out->n_samples--;
            if (c->obs_done > c->out->n_samples) c->obs_done = c->out->n_samples;
            c->replacing = 1;
            if ((rc = record_sample(c, te, y, *mode)) != 0) {
                set_end(c, te, y, *mode);
                return rc;
            }
        }
        set_end(c, te, y, gd->target);
        return VG_OK_TERMINAL;
    }
    *mode = gd->target;
    *t_entry = te;
    return -1;
}

/* The state of a run between the steps of integrate(). */
typedef struct {
    /* y and ynew, f and k7 (FSAL) trade their buffers at every accepted step */
    double ya[VG_MAX_NY], yb[VG_MAX_NY], yt[VG_MAX_NY], *y, *ynew;
    double yu[VG_MAX_NY];  /* in a mode with a projection, the accepted step's end before it */
    /* stages: the flow, then (with a flow_guards kernel) the guards at the stage's state */
    double fa[VG_MAX_NY + VG_MAX_GUARDS], k2[VG_MAX_NY + VG_MAX_GUARDS], k3[VG_MAX_NY + VG_MAX_GUARDS],
        k4[VG_MAX_NY + VG_MAX_GUARDS], k5[VG_MAX_NY + VG_MAX_GUARDS], k6[VG_MAX_NY + VG_MAX_GUARDS],
        k7a[VG_MAX_NY + VG_MAX_GUARDS], *f, *k7;
    double gs[N_INTERIOR + 2][VG_MAX_GUARDS];  /* guards at the step start, interior points, step end */
    double tj[N_INTERIOR + 2];                 /* ... and their times */
    double thr[VG_MAX_GUARDS];                 /* firing thresholds (see entry_guards) */
    int cj[VG_MAX_GUARDS];                     /* per guard, the sub-interval of its crossing (0: none) */
    vg_dense d;                                /* the accepted step's dense output ... */
    int dense_full;                            /* ... for every entry (else only the lazy sel[]) */
    const double *y1;                          /* ... its end (ynew, or yu when projected) */
    double t, h, t_entry;                      /* time, next step size, time of the last mode entry */
    int mode, entering, initial, rejected_last, nf_rejects, n_zero;
    /* the current step */
    double hh, err, tnew, hnext;               /* its size, error norm, end time, the size after it */
    int last, project_samples;                 /* cut short by t_max; samples projected */
    int hook_cut;                              /* cut short to end at the next hook time */
    double t_hook;                             /* the next hook time (with out->hook) */
    long hook_k;                               /* ... its index k: t_hook = t0 + k hook_period */
    int best_i;                                /* the guard of its earliest crossing (< 0: none) ... */
    double best_t;                             /* ... and its time */
} vg_run;

/* What a step of integrate() returns besides a final status (>= 0). */
#define STEP_ON (-1)     /* go on with the next step of this iteration */
#define STEP_AGAIN (-2)  /* start the next iteration (in a new mode, or the step retried smaller) */

static void start(vg_ctx *c, vg_run *s, const vg_system *sys, double t0, const double *y0, int mode0,
                  const double *p, const vg_options *opt, vg_output *out)
{
    c->sys = sys;
    c->p = p;
    c->opt = opt;
    c->out = out;
    c->ny = sys->ny;
    c->t0 = t0;
    c->grid_k = 1;
    c->dt_out = opt->dt_out;
    c->full_status = VG_ERR_CAPACITY;
    c->replacing = 0;
    out->dt_out_end = opt->dt_out;
    out->n_decimations = 0;
    c->cur_sampled = 0;
    c->obs_done = 0;
    c->ev_tol = fmax(opt->event_tol, EVENT_TOL_FLOOR);
    c->lazy = out->discard_samples && out->n_sample_states > 0;
    c->n_sel = out->n_sample_states;
    c->sel = out->sample_states;
    c->ys_scratch = out->rows ? out->rows + 2 : out->y;
    s->y = s->ya;
    s->ynew = s->yb;
    s->f = s->fa;
    s->k7 = s->k7a;
    memcpy(s->y, y0, (size_t)sys->ny * sizeof(double));
    memset(out->y_end, 0, sizeof(out->y_end));
    s->t = t0;
    s->h = 0.0;
    s->t_entry = t0;
    s->mode = mode0;
    s->entering = 1;
    s->initial = 1;
    s->rejected_last = 0;
    s->nf_rejects = 0;
    s->n_zero = 0;
    s->hook_cut = 0;
    s->hook_k = 0;
    s->t_hook = t0;
    out->n_hook_calls = 0;
}

/* Entering the mode (and t0): the projection, the entry sample, the entry guards (a guard firing at
 * once -> its transition, STEP_AGAIN), the first step size. */
static int enter_mode(vg_ctx *c, vg_run *s, const vg_mode *m)
{
    int fire, rc;
    if (!finite_vec(s->y, c->ny) || !call_project(c, m, s->y, s->y)) {
        set_end(c, s->t, s->y, s->mode);
        return VG_ERR_NONFINITE;
    }
    if ((rc = record_sample(c, s->t, s->y, s->mode)) != 0) {
        set_end(c, s->t, s->y, s->mode);
        return rc;
    }
    c->cur_sampled = 1;
    if (!call_stage_guards(c, m, s->y, s->f, s->gs[0])) {
        set_end(c, s->t, s->y, s->mode);
        return VG_ERR_NONFINITE;
    }
    fire = entry_guards(c, m, s->y, s->f, s->gs[0], s->initial, s->thr);
    s->initial = 0;
    if (fire >= 0) {
        rc = transition(c, s->t, s->y, &s->mode, fire, &s->t_entry, &s->n_zero);
        return rc >= 0 ? rc : STEP_AGAIN;
    }
    s->h = (c->opt->h_init > 0.0) ? c->opt->h_init : initial_step(c, m, s->t, s->y, s->f);
    s->rejected_last = 0;
    s->nf_rejects = 0;
    s->entering = 0;
    return STEP_ON;
}

/* One Dormand-Prince trial step of size hh (h, cut to h_max and to t_max) from (t, y): the stages, ynew
 * and the error norm err. Returns whether the step is finite (its stages' guard values too). */
static int trial_step(vg_ctx *c, vg_run *s, const vg_mode *m)
{
    const vg_options *opt = c->opt;
    const int ny = c->ny, ng = m->n_guards;
    /* (distinct arrays: restrict spares the stage loops their overlap checks) */
    const double *restrict y = s->y, *restrict f = s->f;
    double *restrict yt = s->yt, *restrict ynew = s->ynew, *restrict k2 = s->k2, *restrict k3 = s->k3,
           *restrict k4 = s->k4, *restrict k5 = s->k5, *restrict k6 = s->k6, *restrict k7 = s->k7;
    double hh = s->h, err;
    int i, ok;
    s->last = 0;
    if (opt->h_max > 0.0 && hh > opt->h_max) hh = opt->h_max;
    if (hh >= opt->t_max - s->t) {
        hh = opt->t_max - s->t;
        s->last = 1;
    }
    s->hook_cut = 0;
    if (c->out->hook && s->t_hook < opt->t_max && hh >= s->t_hook - s->t) {
        hh = s->t_hook - s->t;
        s->hook_cut = 1;
        s->last = 0;
    }
    /* the stages, unchecked: their finiteness is tested once, below */
    for (i = 0; i < ny; ++i) yt[i] = y[i] + hh * C_A21 * f[i];
    stage(c, m, yt, k2);
    for (i = 0; i < ny; ++i) yt[i] = y[i] + hh * (C_A31 * f[i] + C_A32 * k2[i]);
    stage(c, m, yt, k3);
    for (i = 0; i < ny; ++i) yt[i] = y[i] + hh * (C_A41 * f[i] + C_A42 * k2[i] + C_A43 * k3[i]);
    stage(c, m, yt, k4);
    for (i = 0; i < ny; ++i)
        yt[i] = y[i] + hh * (C_A51 * f[i] + C_A52 * k2[i] + C_A53 * k3[i] + C_A54 * k4[i]);
    stage(c, m, yt, k5);
    for (i = 0; i < ny; ++i)
        yt[i] = y[i] + hh * (C_A61 * f[i] + C_A62 * k2[i] + C_A63 * k3[i] + C_A64 * k4[i] + C_A65 * k5[i]);
    stage(c, m, yt, k6);
    for (i = 0; i < ny; ++i)
        ynew[i] = y[i] + hh * (C_A71 * f[i] + C_A73 * k3[i] + C_A74 * k4[i] + C_A75 * k5[i] + C_A76 * k6[i]);
    stage(c, m, ynew, k7);
    {
        /* two loops: the first (independent components, divisions) vectorises; the sum keeps
         * its order */
        double es[VG_MAX_NY];
        for (i = 0; i < ny; ++i) {
            const double sk = opt->atol + opt->rtol * max2(fabs(y[i]), fabs(ynew[i]));
            const double e =
                hh * (C_E1 * f[i] + C_E3 * k3[i] + C_E4 * k4[i] + C_E5 * k5[i] + C_E6 * k6[i] + C_E7 * k7[i]);
            es[i] = (e / sk) * (e / sk);
        }
        err = 0.0;
        for (i = 0; i < ny; ++i) err += es[i];
    }
    err = sqrt(err / ny);
    s->hh = hh;
    s->err = err;
    /* every component of the error estimate weighs f and k3..k7 (nonzero weights; Inf and NaN
     * propagate), so it is finite exactly when they are; k2 (weight 0) and the stages' guard
     * values are tested directly */
    ok = isfinite(err) && finite_vec(k2, ny);
    if (ok && m->flow_guards) {
        ok = finite_vec(k2 + ny, ng) && finite_vec(k3 + ny, ng) && finite_vec(k4 + ny, ng) &&
             finite_vec(k5 + ny, ng) && finite_vec(k7 + ny, ng);
    }
    return ok;
}

/* The trial step rejected (NaN/Inf in it: shrunk, persistent -> nonfinite; err > 1: the step factor)
 * -> STEP_AGAIN, or accepted: tnew and the next step size hnext. */
static int accept_or_reject(vg_ctx *c, vg_run *s, int finite)
{
    vg_output *out = c->out;
    const double hh = s->hh;
    if (!finite) {
        out->n_rejected++;
        s->rejected_last = 1;
        s->h = FAC_MIN * hh;
        if (++s->nf_rejects > MAX_NONFINITE_REJECTS || s->h < hmin_at(c, s->t))
            return finish(c, VG_ERR_NONFINITE, s->t, s->y, s->mode);
        return STEP_AGAIN;
    }
    s->nf_rejects = 0;
    if (!(s->err <= 1.0)) {
        out->n_rejected++;
        s->rejected_last = 1;
        s->h = hh * step_factor(s->err, 1.0);
        if (s->h < hmin_at(c, s->t)) return finish(c, VG_ERR_STEP, s->t, s->y, s->mode);
        return STEP_AGAIN;
    }
    out->n_steps++;
    s->tnew = s->last ? c->opt->t_max : s->hook_cut ? s->t_hook : s->t + hh;
    s->hnext = hh * step_factor(s->err, s->rejected_last ? 1.0 : FAC_MAX);
    /* a step cut short by t_max or a hook time says nothing about h */
    if ((s->last || s->hook_cut) && s->hnext < s->h) s->hnext = s->h;
    s->rejected_last = 0;
    return STEP_ON;
}

/* Entries [i0, i1) of the accepted step's dense output, from its start y, its end y1 (before a
 * projection) and its stages (one loop for every entry: it vectorises). */
static inline void dense_coefficients(vg_run *s, int i0, int i1)
{
    const double hh = s->hh, *y = s->y, *y1 = s->y1, *f = s->f, *k3 = s->k3, *k4 = s->k4, *k5 = s->k5,
                 *k6 = s->k6, *k7 = s->k7;
    vg_dense *d = &s->d;
    int i;
    for (i = i0; i < i1; ++i) {
        d->r1[i] = y[i];
        d->r2[i] = y1[i] - y[i];
        d->r3[i] = hh * f[i] - d->r2[i];
        d->r4[i] = d->r2[i] - hh * k7[i] - d->r3[i];
        d->r5[i] = hh * (C_D1 * f[i] + C_D3 * k3[i] + C_D4 * k4[i] + C_D5 * k5[i] + C_D6 * k6[i] + C_D7 * k7[i]);
    }
}

/* Every entry of the accepted step's dense output (a lazy run made only the samples' ones): before
 * any use of it beyond the samples, while the step's stages are still there. */
static void ensure_dense(const vg_ctx *c, vg_run *s)
{
    if (s->dense_full) return;
    dense_coefficients(s, 0, c->ny);
    s->dense_full = 1;
}

/* The accepted step's dense output (in a lazy run, the samples' entries), then in a mode with a
 * projection the projected end state. */
static int accepted_end(vg_ctx *c, vg_run *s, const vg_mode *m)
{
    const vg_options *opt = c->opt;
    const int ny = c->ny;
    double *ynew = s->ynew, *yu = s->yu;
    int i;
    s->d.t = s->t;
    s->d.h = s->hh;
    s->y1 = ynew;
    if (c->lazy) { /* the samples' entries now, the rest if an event or a guard check needs them */
        for (i = 0; i < c->n_sel; ++i) dense_coefficients(s, c->sel[i], c->sel[i] + 1);
        s->dense_full = 0;
    } else {
        dense_coefficients(s, 0, ny);
        s->dense_full = 1;
    }
    s->project_samples = m->project != NULL;
    if (m->project) {
        /* the flow (and guards) at the projected end, and projected samples, unless the projection
         * moved the end by less than PROJECT_REEVAL of the error tolerance: the flow then keeps
         * the state on the manifold (the usual case, a constrained flow), k7 is as good as a new
         * evaluation and the dense output stays within the integration error of the manifold */
        uint64_t moved = 0;  /* (a 64-bit mask per entry: the loop vectorises) */
        memcpy(yu, ynew, (size_t)ny * sizeof(double));
        s->y1 = yu;  /* (the dense output is of the step as integrated) */
        if (!call_project(c, m, ynew, ynew)) return finish(c, VG_ERR_NONFINITE, s->t, s->y, s->mode);
        for (i = 0; i < ny; ++i)
            moved |= (uint64_t)(fabs(ynew[i] - yu[i]) > PROJECT_REEVAL * (opt->atol + opt->rtol * fabs(ynew[i])));
        if (moved) ensure_dense(c, s);  /* before k7 changes; projected samples need every entry */
        if (moved && !call_stage(c, m, ynew, s->k7)) return finish(c, VG_ERR_NONFINITE, s->t, s->y, s->mode);
        s->project_samples = moved != 0;
    }
    return STEP_ON;
}

/* The guard values of the accepted step: at the step end, and at the interior points of the
 * (unprojected) dense output unless the stages' values screen them out; *check says whether the
 * interior values were computed (else every value was < 0). */
static int guard_values(vg_ctx *c, vg_run *s, const vg_mode *m, int *check)
{
    const int ny = c->ny, ng = m->n_guards;
    const int screen = m->flow_guards != NULL;
    const double t = s->t, hh = s->hh;
    double(*gs)[VG_MAX_GUARDS] = s->gs;
    int i, j, have_mid = 0;
    *check = !screen || CHECK_EVERY_STEP;
    if (screen)
        memcpy(gs[N_INTERIOR + 1], s->k7 + ny, (size_t)ng * sizeof(double));
    else if (!call_guards(c, m, s->ynew, gs[N_INTERIOR + 1]))
        return finish(c, VG_ERR_NONFINITE, s->t, s->y, s->mode);
    s->tj[0] = t;
    s->tj[N_INTERIOR + 1] = s->tnew;
    for (j = 1; j <= N_INTERIOR; ++j) s->tj[j] = t + hh * THETA[j - 1];
    if (screen) {
        /* the stages' guard values at theta = 1/5, 3/10, 4/5, 8/9 and both ends: all < 0, and
         * every guard far from 0 for its variation over them (FAR_MARGIN), means no crossing
         * in this step; all < 0 with a guard near 0 takes one dense-output value at 11/20 (the
         * gap between the stages) to decide */
        const double *sg[4];
        int near = 0;
        sg[0] = s->k2 + ny;
        sg[1] = s->k3 + ny;
        sg[2] = s->k4 + ny;
        sg[3] = s->k5 + ny;
        for (i = 0; i < ng; ++i) {
            double lo = min2(gs[0][i], gs[N_INTERIOR + 1][i]);
            double hi = max2(gs[0][i], gs[N_INTERIOR + 1][i]);
            for (j = 0; j < 4; ++j) {
                lo = min2(lo, sg[j][i]);
                hi = max2(hi, sg[j][i]);
            }
            *check |= hi >= 0.0;
            near |= hi + FAR_MARGIN * (hi - lo) >= 0.0;
        }
        if (!*check && near) {
            ensure_dense(c, s);
            dense_eval(&s->d, ny, s->tj[SCREEN_DENSE], s->yt);
            if (!call_guards(c, m, s->yt, gs[SCREEN_DENSE])) return finish(c, VG_ERR_NONFINITE, s->t, s->y, s->mode);
            have_mid = 1;
            for (i = 0; i < ng; ++i) *check |= gs[SCREEN_DENSE][i] >= 0.0;
        }
    }
    if (*check) {
        ensure_dense(c, s);
        for (j = 1; j <= N_INTERIOR; ++j) {
            if (have_mid && j == SCREEN_DENSE) continue;
            dense_eval(&s->d, ny, s->tj[j], s->yt);
            if (!call_guards(c, m, s->yt, gs[j])) return finish(c, VG_ERR_NONFINITE, s->t, s->y, s->mode);
        }
    }
    return STEP_ON;
}

/* Per guard, the first sub-interval where g - thr goes from < 0 to >= 0 (thr drops to 0 once g has
 * been < 0; the thresholds carry on to the next step); the earliest such sub-interval holds the
 * earliest event, located there: best_i, best_t. */
static int earliest_crossing(vg_ctx *c, vg_run *s, const vg_mode *m, int check)
{
    const int ng = m->n_guards;
    const double(*gs)[VG_MAX_GUARDS] = (const double(*)[VG_MAX_GUARDS])s->gs;
    double *thr = s->thr;
    int *cj = s->cj;
    int i, j, best_j = N_INTERIOR + 2;
    for (i = 0; i < ng && check; ++i) {
        double th = thr[i];
        cj[i] = 0;
        for (j = 1; j <= N_INTERIOR + 1; ++j) {
            if (th > 0.0 && gs[j - 1][i] < 0.0) th = 0.0;
            if (gs[j - 1][i] - th < 0.0 && gs[j][i] - th >= 0.0) {
                cj[i] = j;
                break;
            }
        }
        if (!cj[i] && gs[N_INTERIOR + 1][i] < 0.0) th = 0.0;
        thr[i] = th;  /* the threshold for the rest of the step and the next one */
        if (cj[i] && cj[i] < best_j) best_j = cj[i];
    }
    if (!check) /* every value was < 0: no crossing, and every threshold drops to 0 */
        for (i = 0; i < ng; ++i) thr[i] = 0.0;
    if (best_j <= N_INTERIOR + 1) {
        ensure_dense(c, s);
        for (i = 0; i < ng; ++i) {
            const int jj = best_j;
            double ti;
            if (cj[i] != jj) continue;
            if (locate(c, m, &s->d, i, thr[i], s->tj[jj - 1], gs[jj - 1][i] - thr[i], s->tj[jj],
                       gs[jj][i] - thr[i], &ti) != 0)
                return finish(c, VG_ERR_NONFINITE, s->t, s->y, s->mode);
            if (s->best_i < 0 || ti < s->best_t) {
                s->best_i = i;
                s->best_t = ti;
            }
        }
    }
    return STEP_ON;
}

/* The event search of the accepted step: best_i (< 0: no crossing) at best_t. */
static int find_event(vg_ctx *c, vg_run *s, const vg_mode *m)
{
    int check, rc;
    s->best_i = -1;
    s->best_t = s->tnew;
    if (m->n_guards <= 0) return STEP_ON;
    rc = guard_values(c, s, m, &check);
    return rc == STEP_ON ? earliest_crossing(c, s, m, check) : rc;
}

/* The step up to its event at best_t: the grid samples before it, the (projected) pre-event state, the
 * transition (-> STEP_AGAIN in the new mode, or the final status). */
static int take_event(vg_ctx *c, vg_run *s, const vg_mode *m)
{
    const double te = s->best_t;
    double ye[VG_MAX_NY];
    int at_end, rc;
    rc = emit_grid(c, m, s->mode, &s->d, s->tnew, s->ynew, te, 0, s->project_samples, &at_end);
    if (rc != 0) {
        set_end(c, s->t, s->y, s->mode);
        return rc;
    }
    while (c->t0 + (double)c->grid_k * c->dt_out <= te) c->grid_k++;  /* te itself: event samples */
    if (te >= s->tnew) {
        memcpy(ye, s->ynew, (size_t)c->ny * sizeof(double));
    } else {
        ensure_dense(c, s);
        dense_eval(&s->d, c->ny, te, ye);
        if (!call_project(c, m, ye, ye)) return finish(c, VG_ERR_NONFINITE, s->t, s->y, s->mode);
    }
    c->cur_sampled = 0;
    s->t = te;
    memcpy(s->y, ye, (size_t)c->ny * sizeof(double));
    rc = transition(c, te, s->y, &s->mode, s->best_i, &s->t_entry, &s->n_zero);
    if (rc >= 0) return rc;
    s->entering = 1;
    return STEP_AGAIN;
}

/* The step without an event: the grid samples up to its end, then (t, y, f) = (tnew, ynew, k7). */
static int advance(vg_ctx *c, vg_run *s, const vg_mode *m)
{
    double *swap;
    int at_end, rc;
    rc = emit_grid(c, m, s->mode, &s->d, s->tnew, s->ynew, s->tnew, 1, s->project_samples, &at_end);
    if (rc != 0) {
        set_end(c, s->t, s->y, s->mode);
        return rc;
    }
    c->cur_sampled = at_end;
    /* (out's end state is written by every exit, not per step) */
    s->t = s->tnew;
    swap = s->y, s->y = s->ynew, s->ynew = swap;
    swap = s->f, s->f = s->k7, s->k7 = swap;
    if (m->n_guards > 0) memcpy(s->gs[0], s->gs[N_INTERIOR + 1], (size_t)m->n_guards * sizeof(double));
    s->h = s->hnext;
    return STEP_ON;
}

/* The hook at its time s->t_hook (= s->t): the call, the next hook time, then (unless the mode is about
 * to be entered, which evaluates them anyway) the flow and the guards at the new inputs; a guard the
 * call moved from < 0 to >= 0 (armed: threshold 0) fires at once. -> STEP_ON, STEP_AGAIN (a transition)
 * or the final status. */
static int call_hook(vg_ctx *c, vg_run *s, const vg_mode *m)
{
    vg_output *out = c->out;
    double g[VG_MAX_GUARDS];
    int i, fire = -1, rc;
    out->n_hook_calls++;
    observe_before(c, s->t);  /* the samples so far see the inputs they were taken under */
    if (out->hook(out->hook_user, s->t, s->y, s->mode) != 0) return finish(c, VG_ERR_HOOK, s->t, s->y, s->mode);
    s->hook_k++;
    s->t_hook = c->t0 + (double)s->hook_k * out->hook_period;
    if (s->entering) return STEP_ON;
    if (!call_stage_guards(c, m, s->y, s->f, g)) return finish(c, VG_ERR_NONFINITE, s->t, s->y, s->mode);
    for (i = 0; i < m->n_guards; ++i) {
        if (fire < 0 && s->thr[i] <= 0.0 && s->gs[0][i] < 0.0 && g[i] >= 0.0) fire = i;
        s->gs[0][i] = g[i];
    }
    if (fire < 0) return STEP_ON;
    rc = transition(c, s->t, s->y, &s->mode, fire, &s->t_entry, &s->n_zero);
    if (rc >= 0) return rc;
    s->entering = 1;
    return STEP_AGAIN;
}

/* The run itself (vg_hybrid_run adds the observables of the last samples): every iteration enters the
 * mode when it has just begun, then takes one trial step; each step returns a final status (>= 0),
 * STEP_ON or STEP_AGAIN. */
static int integrate(vg_ctx *c, const vg_system *sys, double t0, const double *y0, int mode0, const double *p,
                     const vg_options *opt, vg_output *out)
{
    vg_run run, *s = &run;
    if (out) {
        out->n_samples = 0;
        out->n_events = 0;
        out->n_steps = 0;
        out->n_rejected = 0;
        out->n_flow_evals = 0;
        out->t_end = t0;
        out->final_mode = mode0;
    }
    if (!check_args(sys, t0, y0, mode0, opt, out)) return VG_ERR_ARGS;
    start(c, s, sys, t0, y0, mode0, p, opt, out);
    for (;;) {
        const vg_mode *m = &sys->modes[s->mode];
        int rc;
        if (out->hook && s->t >= s->t_hook && s->t < opt->t_max) {
            rc = call_hook(c, s, m);
            if (rc == STEP_AGAIN) continue;
            if (rc >= 0) return rc;
        }
        if (s->entering) {
            rc = enter_mode(c, s, m);
            if (rc == STEP_AGAIN) continue;
            if (rc >= 0) return rc;
        }
        if (s->t >= opt->t_max) return finish(c, VG_OK_TMAX, opt->t_max, s->y, s->mode);
        if (out->n_steps + out->n_rejected >= opt->max_steps)
            return finish(c, VG_ERR_MAX_STEPS, s->t, s->y, s->mode);
        rc = accept_or_reject(c, s, trial_step(c, s, m));
        if (rc == STEP_ON) rc = accepted_end(c, s, m);
        if (rc == STEP_ON) rc = find_event(c, s, m);
        if (rc == STEP_ON) rc = s->best_i >= 0 ? take_event(c, s, m) : advance(c, s, m);
        if (rc >= 0) return rc;
    }
}

int vg_hybrid_run(const vg_system *sys, double t0, const double *y0, int mode0, const double *p,
                  const vg_options *opt, vg_output *out)
{
    vg_ctx c;
    int rc;
    c.out = NULL;
    rc = integrate(&c, sys, t0, y0, mode0, p, opt, out);
    if (c.out) observe_pending(&c);
    return rc;
}

#define ABI_STRUCT(s) {#s, 0L, (long)sizeof(s)}
#define ABI_FIELD(s, f) {#s "." #f, (long)offsetof(s, f), (long)sizeof(((s *)0)->f)}
#define ABI_CONST(c) {#c, (long)(c), 0L}

const vg_abi_entry *vg_abi(void)
{
    static const vg_abi_entry table[] = {
        ABI_STRUCT(vg_options),
        ABI_FIELD(vg_options, t_max), ABI_FIELD(vg_options, rtol), ABI_FIELD(vg_options, atol),
        ABI_FIELD(vg_options, h_init), ABI_FIELD(vg_options, h_max), ABI_FIELD(vg_options, dt_out),
        ABI_FIELD(vg_options, event_tol), ABI_FIELD(vg_options, max_steps),
        ABI_FIELD(vg_options, max_zero_time_events),
        ABI_STRUCT(vg_output),
        ABI_FIELD(vg_output, cap_samples), ABI_FIELD(vg_output, t), ABI_FIELD(vg_output, y),
        ABI_FIELD(vg_output, obs), ABI_FIELD(vg_output, mode), ABI_FIELD(vg_output, cap_events),
        ABI_FIELD(vg_output, ev_t), ABI_FIELD(vg_output, ev_from), ABI_FIELD(vg_output, ev_to),
        ABI_FIELD(vg_output, ev_guard), ABI_FIELD(vg_output, n_samples), ABI_FIELD(vg_output, n_events),
        ABI_FIELD(vg_output, final_mode), ABI_FIELD(vg_output, n_steps), ABI_FIELD(vg_output, n_rejected),
        ABI_FIELD(vg_output, n_flow_evals), ABI_FIELD(vg_output, t_end), ABI_FIELD(vg_output, y_end),
        ABI_FIELD(vg_output, rows), ABI_FIELD(vg_output, grow), ABI_FIELD(vg_output, dt_out_end),
        ABI_FIELD(vg_output, n_decimations), ABI_FIELD(vg_output, on_sample),
        ABI_FIELD(vg_output, sample_user), ABI_FIELD(vg_output, discard_samples),
        ABI_FIELD(vg_output, hook_period), ABI_FIELD(vg_output, hook), ABI_FIELD(vg_output, hook_user),
        ABI_FIELD(vg_output, n_hook_calls), ABI_FIELD(vg_output, n_sample_states),
        ABI_FIELD(vg_output, sample_states),
        ABI_CONST(VG_MAX_NY), ABI_CONST(VG_MAX_GUARDS),
        ABI_CONST(VG_TERMINAL_DRY), ABI_CONST(VG_TERMINAL_SINGULAR), ABI_CONST(VG_TERMINAL_USER),
        ABI_CONST(VG_OK_TERMINAL), ABI_CONST(VG_OK_TMAX), ABI_CONST(VG_ERR_CAPACITY), ABI_CONST(VG_ERR_STEP),
        ABI_CONST(VG_ERR_NONFINITE), ABI_CONST(VG_ERR_ZENO), ABI_CONST(VG_ERR_ARGS),
        ABI_CONST(VG_ERR_SAMPLE_CAP), ABI_CONST(VG_ERR_MAX_STEPS), ABI_CONST(VG_ERR_EVENT_CAP), ABI_CONST(VG_ERR_HOOK),
        ABI_CONST(VG_GROW_OK), ABI_CONST(VG_GROW_DECIMATE), ABI_CONST(VG_GROW_STOP),
        {NULL, 0L, 0L},
    };
    return table;
}
