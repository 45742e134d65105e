/* vg_inputs.c: the table hook declared in vg_inputs.h. */
#include "vg_inputs.h"

#include <math.h>
#include <stddef.h>

/* a time within this many knot intervals (relative) of a knot is on it: t0 + k dt computed by a
   caller and by the hook's schedule need not agree to the last bit */
#define KNOT_SNAP 1e-9

int vg_input_table_hook(void *user, double t, const double *y, int mode)
{
    const vg_input_table *tb = (const vg_input_table *)user;
    const int nu = tb->n_u, nx = tb->n_x, last = tb->n_knots - 1;
    double s = (t - tb->t0) / tb->dt, w;
    int k, j, i;
    (void)mode;
    if (!(s > 0.0)) s = 0.0;   /* also NaN */
    if (fabs(s - nearbyint(s)) <= KNOT_SNAP * fmax(1.0, s)) s = nearbyint(s);  /* t on a knot, to rounding */
    if (s >= (double)last) {
        k = last;
        w = 0.0;
    } else {
        k = (int)floor(s);
        w = s - (double)k;
    }
    for (j = 0; j < nu; ++j) {
        const double *u0 = tb->u + (long)k * nu;
        double v = w > 0.0 ? u0[j] + w * (u0[nu + j] - u0[j]) : u0[j];
        if (tb->K && nx > 0) {
            const double *K = tb->K + ((long)k * nu + j) * nx;
            const double *r0 = tb->x_ref + (long)k * nx;
            for (i = 0; i < nx; ++i) {
                const double r = w > 0.0 ? r0[i] + w * (r0[nx + i] - r0[i]) : r0[i];
                v += K[i] * (r - y[tb->y_index[i]]);
            }
        }
        if (!isfinite(v)) return 1;
        tb->p[tb->p_index[j]] = v;
    }
    return 0;
}

#define ABI_FIELD(f) {"vg_input_table." #f, (long)offsetof(vg_input_table, f), (long)sizeof(((vg_input_table *)0)->f)}

const vg_abi_entry *vg_inputs_abi(void)
{
    static const vg_abi_entry table[] = {
        {"vg_input_table", 0L, (long)sizeof(vg_input_table)},
        ABI_FIELD(p), ABI_FIELD(n_u), ABI_FIELD(p_index), ABI_FIELD(n_knots), ABI_FIELD(t0), ABI_FIELD(dt),
        ABI_FIELD(u), ABI_FIELD(n_x), ABI_FIELD(y_index), ABI_FIELD(x_ref), ABI_FIELD(K),
        {NULL, 0L, 0L},
    };
    return table;
}
