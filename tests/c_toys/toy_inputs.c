/* Toys for the sampled-input hook (tests/test_inputs.py): x' = p[0], the hook writing p.
 * "ramp": no guard; "ramp_guard": terminal VG_TERMINAL_DRY when p[1] - 1 >= 0 (only a hook moves it). */
#include <stddef.h>

#include "vg_hybrid.h"

static void ramp_flow(const double *y, const double *p, double *o)
{
    (void)y;
    o[0] = p[0];
}
static void ramp_obs(const double *y, const double *p, double *o)
{
    o[0] = p[0] + 0.0 * y[0];
}
static void ramp_guards(const double *y, const double *p, double *o)
{
    o[0] = p[1] - 1.0 + 0.0 * y[0];
}
static const vg_mode ramp_modes[] = {{"free", ramp_flow, NULL, 0, NULL, NULL, ramp_obs, NULL, NULL}};
static const vg_system ramp_sys = {1, 1, 1, ramp_modes};
int toy_ramp_run(double t0, const double *y0, int mode0, const double *p, const vg_options *opt, vg_output *out)
{
    return vg_hybrid_run(&ramp_sys, t0, y0, mode0, p, opt, out);
}
static const vg_guard ramp_gt[] = {{VG_TERMINAL_DRY, NULL}};
static const vg_mode ramp_guard_modes[] = {{"free", ramp_flow, ramp_guards, 1, ramp_gt, NULL, ramp_obs, NULL, NULL}};
static const vg_system ramp_guard_sys = {1, 1, 1, ramp_guard_modes};
int toy_ramp_guard_run(double t0, const double *y0, int mode0, const double *p, const vg_options *opt,
                       vg_output *out)
{
    return vg_hybrid_run(&ramp_guard_sys, t0, y0, mode0, p, opt, out);
}
