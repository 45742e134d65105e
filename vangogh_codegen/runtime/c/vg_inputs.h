/* vg_inputs.h: a sampled-input hook (vg_output.hook of vg_hybrid.h) that writes parameter entries from a
 * table: a feedforward schedule with optional tracking feedback, held between the hook's calls.
 *
 *   u_j(t) = u_ff_j(t) + sum_i K_k[j][i] (x_ref_i(t) - y[y_index[i]])     written to p[p_index[j]]
 *
 * u_ff and x_ref are linear between the knots t_k = t0 + k dt (k = 0 .. n_knots - 1) and held at the
 * first and last knot outside them; K_k (knot k's gains, on [t_k, t_k+1)) is piecewise constant.
 * Hand-written runtime core of vangogh-codegen; C99, libm only, no allocation.
 */
#ifndef VG_INPUTS_H
#define VG_INPUTS_H

#include "vg_hybrid.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    double *p;            /* the run's parameter vector (the one passed to the run): entries written */
    int n_u;              /* inputs */
    const int *p_index;   /* [n_u] the entry of p input j writes */
    int n_knots;          /* >= 1 */
    double t0, dt;        /* knot k at t0 + k dt (dt > 0) */
    const double *u;      /* [n_knots * n_u] the feedforward at the knots, row-major */
    int n_x;              /* tracked state entries (0: feedforward only) */
    const int *y_index;   /* [n_x] the state entries tracked */
    const double *x_ref;  /* [n_knots * n_x] their reference at the knots (NULL when n_x = 0) */
    const double *K;      /* [n_knots * n_u * n_x] the gains, row-major (NULL: no feedback) */
} vg_input_table;

/* The hook (vg_hook_fn) for a vg_input_table passed as user; returns 1 (the run stops with
 * VG_ERR_HOOK) when an input comes out non-finite, else 0. */
int vg_input_table_hook(void *user, double t, const double *y, int mode);

/* The struct's layout, for bindings to check theirs against (as vg_abi of vg_hybrid.h). */
const vg_abi_entry *vg_inputs_abi(void);

#ifdef __cplusplus
}
#endif
#endif /* VG_INPUTS_H */
