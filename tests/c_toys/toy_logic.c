/* Toy hybrid systems exercising the integrator's logic (tests/test_hybrid_core.py). */
#include <math.h>
#include <stddef.h>

#include "vg_hybrid.h"

#define UNUSED(x) (void)(x)

/* ---- clock: y = (tau); p = (centre, half_width); guard hw^2 - (tau - centre)^2 -> terminal USER.
 * Positive only on a short window: both ends of a long step see it negative. ---- */
static void clock_flow(const double *y, const double *p, double *o)
{
    UNUSED(y);
    UNUSED(p);
    o[0] = 1.0;
}
static void window_guards(const double *y, const double *p, double *o)
{
    o[0] = p[1] * p[1] - (y[0] - p[0]) * (y[0] - p[0]);
}
static void clock_obs(const double *y, const double *p, double *o)
{
    UNUSED(p);
    o[0] = y[0];
}
static const vg_guard window_gt[] = {{VG_TERMINAL_USER, NULL}};
static const vg_mode window_modes[] = {{"clock", clock_flow, window_guards, 1, window_gt, NULL, clock_obs, NULL, NULL}};
static const vg_system window_sys = {1, 1, 1, window_modes};
int toy_window_run(double t0, const double *y0, int mode0, const double *p, const vg_options *opt, vg_output *out)
{
    return vg_hybrid_run(&window_sys, t0, y0, mode0, p, opt, out);
}
/* the same with a flow_guards kernel: the stages screen the interior checks */
static void clock_flow_guards(const double *y, const double *p, double *o)
{
    clock_flow(y, p, o);
    window_guards(y, p, o + 1);
}
static const vg_mode window_fused_modes[] = {
    {"clock", clock_flow, window_guards, 1, window_gt, NULL, clock_obs, clock_flow_guards, NULL}};
static const vg_system window_fused_sys = {1, 1, 1, window_fused_modes};
int toy_window_fused_run(double t0, const double *y0, int mode0, const double *p, const vg_options *opt,
                         vg_output *out)
{
    return vg_hybrid_run(&window_fused_sys, t0, y0, mode0, p, opt, out);
}

/* ---- chains of zero-time transitions: y = (tau, count).
 * modes 0 -> 1 -> 2 -> 3 fire at once (guard +1, reset count += 1); mode 3 just flows;
 * modes 4 <-> 5 fire at once forever (Zeno). ---- */
static void chain_flow(const double *y, const double *p, double *o)
{
    UNUSED(y);
    UNUSED(p);
    o[0] = 1.0;
    o[1] = 0.0;
}
static void chain_guards(const double *y, const double *p, double *o)
{
    UNUSED(y);
    UNUSED(p);
    o[0] = 1.0;
}
static void chain_count(const double *y, const double *p, double *o)
{
    UNUSED(p);
    o[0] = y[0];
    o[1] = y[1] + 1.0;
}
static void chain_obs(const double *y, const double *p, double *o)
{
    UNUSED(p);
    o[0] = y[1];
}
static const vg_guard chain_to1[] = {{1, chain_count}};
static const vg_guard chain_to2[] = {{2, chain_count}};
static const vg_guard chain_to3[] = {{3, chain_count}};
static const vg_guard chain_to4[] = {{4, chain_count}};
static const vg_guard chain_to5[] = {{5, chain_count}};
static const vg_mode chain_modes[] = {
    {"c0", chain_flow, chain_guards, 1, chain_to1, NULL, chain_obs, NULL, NULL},
    {"c1", chain_flow, chain_guards, 1, chain_to2, NULL, chain_obs, NULL, NULL},
    {"c2", chain_flow, chain_guards, 1, chain_to3, NULL, chain_obs, NULL, NULL},
    {"c3", chain_flow, NULL, 0, NULL, NULL, chain_obs, NULL, NULL},
    {"z4", chain_flow, chain_guards, 1, chain_to5, NULL, chain_obs, NULL, NULL},
    {"z5", chain_flow, chain_guards, 1, chain_to4, NULL, chain_obs, NULL, NULL},
};
static const vg_system chain_sys = {2, 1, 6, chain_modes};
int toy_chain_run(double t0, const double *y0, int mode0, const double *p, const vg_options *opt, vg_output *out)
{
    return vg_hybrid_run(&chain_sys, t0, y0, mode0, p, opt, out);
}

/* ---- NaN sources: y = (tau, s).
 * mode 0: ds/dt = sqrt(1 - tau) (NaN past tau = 1); mode 1: guard NaN once tau > 0.5 ---- */
static void nan_flow(const double *y, const double *p, double *o)
{
    UNUSED(p);
    o[0] = 1.0;
    o[1] = sqrt(1.0 - y[0]);
}
static void nan_flow_ok(const double *y, const double *p, double *o)
{
    UNUSED(y);
    UNUSED(p);
    o[0] = 1.0;
    o[1] = 0.0;
}
static void nan_guards(const double *y, const double *p, double *o)
{
    UNUSED(p);
    o[0] = (y[0] > 0.5) ? NAN : -1.0;
}
static void nan_obs(const double *y, const double *p, double *o)
{
    UNUSED(p);
    o[0] = y[1];
}
static const vg_guard nan_gt[] = {{VG_TERMINAL_USER, NULL}};
static const vg_mode nan_modes[] = {
    {"nan_flow", nan_flow, NULL, 0, NULL, NULL, nan_obs, NULL, NULL},
    {"nan_guard", nan_flow_ok, nan_guards, 1, nan_gt, NULL, nan_obs, NULL, NULL},
};
static const vg_system nan_sys = {2, 1, 2, nan_modes};
int toy_nan_run(double t0, const double *y0, int mode0, const double *p, const vg_options *opt, vg_output *out)
{
    return vg_hybrid_run(&nan_sys, t0, y0, mode0, p, opt, out);
}

/* ---- too many states (ny = 65): must be rejected with VG_ERR_ARGS ---- */
static void big_flow(const double *y, const double *p, double *o)
{
    int i;
    UNUSED(p);
    for (i = 0; i < 65; ++i) o[i] = -y[i];
}
static const vg_mode big_modes[] = {{"big", big_flow, NULL, 0, NULL, NULL, NULL, NULL, NULL}};
static const vg_system big_sys = {65, 0, 1, big_modes};
int toy_big_run(double t0, const double *y0, int mode0, const double *p, const vg_options *opt, vg_output *out)
{
    return vg_hybrid_run(&big_sys, t0, y0, mode0, p, opt, out);
}
