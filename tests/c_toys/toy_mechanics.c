/* Toy hybrid systems with closed-form solutions (tests/test_hybrid_core.py). */
#include <math.h>
#include <stddef.h>

#include "vg_hybrid.h"

#define UNUSED(x) (void)(x)

/* ---- harmonic oscillator: y = (x, v), p = (omega); obs = (energy per unit mass) ---- */
static void osc_flow(const double *y, const double *p, double *o)
{
    o[0] = y[1];
    o[1] = -p[0] * p[0] * y[0];
}
static void osc_obs(const double *y, const double *p, double *o)
{
    o[0] = 0.5 * (y[1] * y[1] + p[0] * p[0] * y[0] * y[0]);
}
static const vg_mode osc_modes[] = {{"free", osc_flow, NULL, 0, NULL, NULL, osc_obs, NULL, NULL}};
static const vg_system osc_sys = {2, 1, 1, osc_modes};
int toy_osc_run(double t0, const double *y0, int mode0, const double *p, const vg_options *opt, vg_output *out)
{
    return vg_hybrid_run(&osc_sys, t0, y0, mode0, p, opt, out);
}

/* ---- bouncing ball: y = (x, v), p = (g, e); guard -x -> same mode with v -> -e v ---- */
static void ball_flow(const double *y, const double *p, double *o)
{
    o[0] = y[1];
    o[1] = -p[0];
}
static void ball_guards(const double *y, const double *p, double *o)
{
    UNUSED(p);
    o[0] = -y[0];
}
static void ball_reset(const double *y, const double *p, double *o)
{
    o[0] = y[0];
    o[1] = -p[1] * y[1];
}
static void ball_obs(const double *y, const double *p, double *o)
{
    o[0] = 0.5 * y[1] * y[1] + p[0] * y[0];
}
static const vg_guard ball_gt[] = {{0, ball_reset}};
static const vg_mode ball_modes[] = {{"flight", ball_flow, ball_guards, 1, ball_gt, NULL, ball_obs, NULL, NULL}};
static const vg_system ball_sys = {2, 1, 1, ball_modes};
int toy_ball_run(double t0, const double *y0, int mode0, const double *p, const vg_options *opt, vg_output *out)
{
    return vg_hybrid_run(&ball_sys, t0, y0, mode0, p, opt, out);
}
static void ball_flow_guards(const double *y, const double *p, double *o)
{
    ball_flow(y, p, o);
    ball_guards(y, p, o + 2);
}
/* observe at n points (strided), as the generated _batch kernels */
static void ball_obs_batch(int n, const double *ys, int y_stride, const double *p, double *outs, int out_stride)
{
    int i;
    for (i = 0; i < n; ++i) ball_obs(ys + (size_t)i * y_stride, p, outs + (size_t)i * out_stride);
}
/* the same system with a fused stage kernel and a batch observe */
static const vg_mode ball_fused_modes[] = {
    {"flight", ball_flow, ball_guards, 1, ball_gt, NULL, ball_obs, ball_flow_guards, ball_obs_batch}};
static const vg_system ball_fused_sys = {2, 1, 1, ball_fused_modes};
int toy_ball_fused_run(double t0, const double *y0, int mode0, const double *p, const vg_options *opt,
                       vg_output *out)
{
    return vg_hybrid_run(&ball_fused_sys, t0, y0, mode0, p, opt, out);
}

/* ---- one-sided spring-damper wall: y = (x, v), p = (m, k, c, F); x > 0 is compression.
 * mode 0 free (guard x -> 1), mode 1 contact (guard -x -> 0); obs = (wall force) ---- */
static void wall_free_flow(const double *y, const double *p, double *o)
{
    o[0] = y[1];
    o[1] = p[3] / p[0];
}
static void wall_contact_flow(const double *y, const double *p, double *o)
{
    o[0] = y[1];
    o[1] = (p[3] - p[1] * y[0] - p[2] * y[1]) / p[0];
}
static void wall_free_guards(const double *y, const double *p, double *o)
{
    UNUSED(p);
    o[0] = y[0];
}
static void wall_contact_guards(const double *y, const double *p, double *o)
{
    UNUSED(p);
    o[0] = -y[0];
}
static void wall_free_obs(const double *y, const double *p, double *o)
{
    UNUSED(y);
    UNUSED(p);
    o[0] = 0.0;
}
static void wall_contact_obs(const double *y, const double *p, double *o)
{
    o[0] = p[1] * y[0] + p[2] * y[1];
}
static const vg_guard wall_free_gt[] = {{1, NULL}};
static const vg_guard wall_contact_gt[] = {{0, NULL}};
static const vg_mode wall_modes[] = {
    {"free", wall_free_flow, wall_free_guards, 1, wall_free_gt, NULL, wall_free_obs, NULL, NULL},
    {"contact", wall_contact_flow, wall_contact_guards, 1, wall_contact_gt, NULL, wall_contact_obs, NULL, NULL},
};
static const vg_system wall_sys = {2, 1, 2, wall_modes};
int toy_wall_run(double t0, const double *y0, int mode0, const double *p, const vg_options *opt, vg_output *out)
{
    return vg_hybrid_run(&wall_sys, t0, y0, mode0, p, opt, out);
}

/* ---- viscous sliding: y = (x, v), p = (m, c, v_stop); terminal when v <= v_stop ---- */
static void slide_flow(const double *y, const double *p, double *o)
{
    o[0] = y[1];
    o[1] = -p[1] * y[1] / p[0];
}
static void slide_guards(const double *y, const double *p, double *o)
{
    o[0] = p[2] - y[1];
}
static void slide_obs(const double *y, const double *p, double *o)
{
    o[0] = p[1] * y[1] * y[1];  /* dissipated power */
}
static const vg_guard slide_gt[] = {{VG_TERMINAL_DRY, NULL}};
static const vg_mode slide_modes[] = {{"slide", slide_flow, slide_guards, 1, slide_gt, NULL, slide_obs, NULL, NULL}};
static const vg_system slide_sys = {2, 1, 1, slide_modes};
int toy_slide_run(double t0, const double *y0, int mode0, const double *p, const vg_options *opt, vg_output *out)
{
    return vg_hybrid_run(&slide_sys, t0, y0, mode0, p, opt, out);
}

/* ---- unit circle with a radial drift removed by the projection: y = (x, y), p = (omega, drift);
 * guard y (upward crossing of the positive x axis) -> same mode ---- */
static void circle_flow(const double *y, const double *p, double *o)
{
    o[0] = -p[0] * y[1] + p[1] * y[0];
    o[1] = p[0] * y[0] + p[1] * y[1];
}
static void circle_guards(const double *y, const double *p, double *o)
{
    UNUSED(p);
    o[0] = y[1];
}
static void circle_project(const double *y, const double *p, double *o)
{
    const double r = sqrt(y[0] * y[0] + y[1] * y[1]);
    UNUSED(p);
    o[0] = y[0] / r;
    o[1] = y[1] / r;
}
static void circle_obs(const double *y, const double *p, double *o)
{
    UNUSED(p);
    o[0] = sqrt(y[0] * y[0] + y[1] * y[1]);
}
static const vg_guard circle_gt[] = {{0, NULL}};
static const vg_mode circle_modes[] = {
    {"circle", circle_flow, circle_guards, 1, circle_gt, circle_project, circle_obs, NULL, NULL}};
static const vg_system circle_sys = {2, 1, 1, circle_modes};
int toy_circle_run(double t0, const double *y0, int mode0, const double *p, const vg_options *opt, vg_output *out)
{
    return vg_hybrid_run(&circle_sys, t0, y0, mode0, p, opt, out);
}
