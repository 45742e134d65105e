/* The lower bound of the tilted brush's stroke (benchmarks/bench_tilted.py, issue 15.1): fixed-step RK4
 * over the generated 3-link forward dynamics com3_forward_dynamics (tau = constant torques minus joint
 * damping, no contact model), compiled with generated/c/vangogh_com3.c as bench_kernels.c is with
 * vangogh_com2.c. */
#include "vangogh_com3.h"

static void free_arm3_rhs(const double *y, const double *p, const double *tau0, double d, double *dy)
{
    double tau[3];
    int j;
    for (j = 0; j < 3; ++j) tau[j] = tau0[j] - d * y[3 + j];
    com3_forward_dynamics(y, y + 3, tau, p, dy + 3);
    for (j = 0; j < 3; ++j) dy[j] = y[3 + j];
}

/* nsteps classical RK4 steps of h over (q1..q3, dq1..dq3); writes y_end[6], returns the evaluations. */
long vgb_rk4_free_arm3(const double *y0, const double *p, const double *tau0, double d, double h, long nsteps,
                       double *y_end)
{
    double y[6], k1[6], k2[6], k3[6], k4[6], tmp[6];
    long s;
    int j;
    for (j = 0; j < 6; ++j) y[j] = y0[j];
    for (s = 0; s < nsteps; ++s) {
        free_arm3_rhs(y, p, tau0, d, k1);
        for (j = 0; j < 6; ++j) tmp[j] = y[j] + 0.5 * h * k1[j];
        free_arm3_rhs(tmp, p, tau0, d, k2);
        for (j = 0; j < 6; ++j) tmp[j] = y[j] + 0.5 * h * k2[j];
        free_arm3_rhs(tmp, p, tau0, d, k3);
        for (j = 0; j < 6; ++j) tmp[j] = y[j] + h * k3[j];
        free_arm3_rhs(tmp, p, tau0, d, k4);
        for (j = 0; j < 6; ++j) y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
    }
    for (j = 0; j < 6; ++j) y_end[j] = y[j];
    return 4 * nsteps;
}
