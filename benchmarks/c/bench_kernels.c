/* Benchmark drivers for the generated 2-link centre_of_mass kernels (benchmarks/bench.py).
 *
 * Compiled by bench.py with vangogh_codegen.runtime.build.build_shared_library together with
 * generated/c/vangogh_com2.c (same flags as the project's library, no LTO, so the kernels stay
 * real calls into another translation unit).  Every loop varies the kernel's inputs and folds the
 * outputs into a returned checksum, so the compiler can neither hoist nor drop the calls.
 */
#include "vangogh_com2.h"

/* n calls of com2_mass_matrix with q varying every call; returns a checksum of the outputs. */
double vgb_mass_matrix_loop(long n, const double *p)
{
    double q[2], out[4], acc = 0.0;
    long i;
    for (i = 0; i < n; ++i) {
        q[0] = 0.3 + 1e-7 * (double)i;
        q[1] = -0.5 + 1e-4 * (double)(i & 1023);
        com2_mass_matrix(q, p, out);
        acc += out[0] + out[1] + out[3];
    }
    return acc;
}

/* n calls of com2_forward_dynamics with q, dq and tau varying every call; returns a checksum. */
double vgb_forward_dynamics_loop(long n, const double *p)
{
    double q[2], dq[2], tau[2], out[2], acc = 0.0;
    long i;
    for (i = 0; i < n; ++i) {
        double s = 1e-7 * (double)i;
        q[0] = 0.3 + s;
        q[1] = -0.5 + 1e-4 * (double)(i & 1023);
        dq[0] = 0.1 - s;
        dq[1] = 0.2 + 0.5 * s;
        tau[0] = 1.0 + s;
        tau[1] = 0.5 - s;
        com2_forward_dynamics(q, dq, tau, p, out);
        acc += out[0] + out[1];
    }
    return acc;
}

/* y' = (dq, ddq) of the free arm with tau = (tau1 - d dq1, tau2 - d dq2): no contact model. */
static void free_arm_rhs(void (*fd)(const double *, const double *, const double *, const double *, double *),
                         const double *y, const double *p, double tau1, double tau2, double d, double *dy)
{
    double tau[2];
    tau[0] = tau1 - d * y[2];
    tau[1] = tau2 - d * y[3];
    fd(y, y + 2, tau, p, dy + 2);
    dy[0] = y[2];
    dy[1] = y[3];
}

/* A forward-dynamics kernel with com2_forward_dynamics's signature. */
typedef void (*vgb_fd)(const double *q, const double *dq, const double *tau, const double *p, double *out);

/* Fixed-step classical RK4 over (q1, q2, dq1, dq2) with the forward dynamics fd, nsteps steps of h;
 * writes the end state to y_end[4] and returns the number of evaluations (4 per step). */
long vgb_rk4_free_arm_with(vgb_fd fd, const double *y0, const double *p, double tau1, double tau2, double d,
                           double h, long nsteps, double *y_end);

/* vgb_rk4_free_arm_with over the generated com2_forward_dynamics: the benchmark's lower bound. */
long vgb_rk4_free_arm(const double *y0, const double *p, double tau1, double tau2, double d,
                      double h, long nsteps, double *y_end)
{
    return vgb_rk4_free_arm_with(com2_forward_dynamics, y0, p, tau1, tau2, d, h, nsteps, y_end);
}

long vgb_rk4_free_arm_with(vgb_fd fd, const double *y0, const double *p, double tau1, double tau2, double d,
                           double h, long nsteps, double *y_end)
{
    double y[4], k1[4], k2[4], k3[4], k4[4], tmp[4];
    long s;
    int j;
    for (j = 0; j < 4; ++j) y[j] = y0[j];
    for (s = 0; s < nsteps; ++s) {
        free_arm_rhs(fd, y, p, tau1, tau2, d, k1);
        for (j = 0; j < 4; ++j) tmp[j] = y[j] + 0.5 * h * k1[j];
        free_arm_rhs(fd, tmp, p, tau1, tau2, d, k2);
        for (j = 0; j < 4; ++j) tmp[j] = y[j] + 0.5 * h * k2[j];
        free_arm_rhs(fd, tmp, p, tau1, tau2, d, k3);
        for (j = 0; j < 4; ++j) tmp[j] = y[j] + h * k3[j];
        free_arm_rhs(fd, tmp, p, tau1, tau2, d, k4);
        for (j = 0; j < 4; ++j) y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
    }
    for (j = 0; j < 4; ++j) y_end[j] = y[j];
    return 4 * nsteps;
}

/* One arm of n joints: y = (q, dq), tau_i = tau[i] - d dq_i, nsteps RK4 steps of h; inlined with n a
 * constant below, so that its loops are unrolled as in a hand-written loop for that arm (with n a
 * variable the loop cost 2x the 3-joint arm's hand-written one, benchmarks/bench_tilted.py). */
static inline long rk4_free_arm_fixed(vgb_fd fd, const int n, const double *y0, const double *p,
                                      const double *tau_in, double d, double h, long nsteps, double *y_end)
{
    double y[16], k1[16], k2[16], k3[16], k4[16], tmp[16], tau[8];
    long s;
    int j;
    for (j = 0; j < 2 * n; ++j) y[j] = y0[j];
    for (s = 0; s < nsteps; ++s) {
        for (j = 0; j < n; ++j) tau[j] = tau_in[j] - d * y[n + j];
        fd(y, y + n, tau, p, k1 + n);
        for (j = 0; j < n; ++j) k1[j] = y[n + j];
        for (j = 0; j < 2 * n; ++j) tmp[j] = y[j] + 0.5 * h * k1[j];
        for (j = 0; j < n; ++j) tau[j] = tau_in[j] - d * tmp[n + j];
        fd(tmp, tmp + n, tau, p, k2 + n);
        for (j = 0; j < n; ++j) k2[j] = tmp[n + j];
        for (j = 0; j < 2 * n; ++j) tmp[j] = y[j] + 0.5 * h * k2[j];
        for (j = 0; j < n; ++j) tau[j] = tau_in[j] - d * tmp[n + j];
        fd(tmp, tmp + n, tau, p, k3 + n);
        for (j = 0; j < n; ++j) k3[j] = tmp[n + j];
        for (j = 0; j < 2 * n; ++j) tmp[j] = y[j] + h * k3[j];
        for (j = 0; j < n; ++j) tau[j] = tau_in[j] - d * tmp[n + j];
        fd(tmp, tmp + n, tau, p, k4 + n);
        for (j = 0; j < n; ++j) k4[j] = tmp[n + j];
        for (j = 0; j < 2 * n; ++j) y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
    }
    for (j = 0; j < 2 * n; ++j) y_end[j] = y[j];
    return 4 * nsteps;
}

/* vgb_rk4_free_arm_with for an arm of n <= 8 joints (the 3-joint arms: coms3, com3): y = (q, dq),
 * tau_i = tau[i] - d dq_i, nsteps RK4 steps of h; returns the number of evaluations (4 per step). */
long vgb_rk4_free_arm_n(vgb_fd fd, int n, const double *y0, const double *p, const double *tau_in, double d,
                        double h, long nsteps, double *y_end)
{
    switch (n) {
    case 2: return rk4_free_arm_fixed(fd, 2, y0, p, tau_in, d, h, nsteps, y_end);
    case 3: return rk4_free_arm_fixed(fd, 3, y0, p, tau_in, d, h, nsteps, y_end);
    default:
        if (n < 1 || n > 8) return -1;
        return rk4_free_arm_fixed(fd, n, y0, p, tau_in, d, h, nsteps, y_end);
    }
}
