/* vg_batch.h: many outputs-only runs of one system in one call (a sweep's chunk).
 *
 * Hand-written runtime, C99, libm only. vg_batch_run runs `n_runs` strokes one after the other through
 * a system's run wrapper (the generated <system>_run, or any function with its signature), each from
 * its own parameter vector and initial state, keeping no sample: every sample goes to a vg_stroke
 * accumulator (vg_stroke.h) configured from `stroke_cfg`, exactly as one run with
 * `discard_samples = 1` and `on_sample = vg_stroke_sample` does (the same numbers bit for bit). What
 * each run leaves: its vg_batch_result, its accumulator (strokes[i], finished), its final state
 * (y_end + i * ny), its events (appended to the batch's event arrays at res[i].ev_offset) and its
 * stretch-edge volumes (appended to edge_vol at strokes[i].edge_vol - edge_vol).
 *
 * Every run gets the same capacities as a run on its own (cap_events transitions, cap_edges edges): a
 * run starts only when that much room is left in the batch's buffers; otherwise the call returns the
 * number of runs done so far (the caller calls again with the rest). Returns -1 for invalid arguments.
 */
#ifndef VG_BATCH_H
#define VG_BATCH_H

#include "vg_hybrid.h"
#include "vg_stroke.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A system's run wrapper (the signature of the generated <system>_run). */
typedef int (*vg_run_fn)(double t0, const double *y0, int mode0, const double *p, const vg_options *opt,
                         vg_output *out);

typedef struct {
    int status;          /* VG_OK_* / VG_ERR_* */
    int final_mode;
    int n_events;
    int ev_offset;       /* first event of this run in the batch's event arrays */
    int n_samples;       /* samples the run wrote (and the accumulator saw) */
    int n_decimations;
    long n_steps, n_rejected, n_flow_evals;
    double t_end;
    double dt_out_end;
} vg_batch_result;

/* The ABI of vg_batch_result (as vg_abi of vg_hybrid.h; a NULL name ends it). */
const vg_abi_entry *vg_batch_abi(void);

/* Run i (0 <= i < n_runs) starts at (t0, Y0 + i * ny, mode0) with P + i * n_p, options opt. `scratch`
 * holds one sample row (2 + ny + n_obs doubles). ev_* have cap_events_total entries, edge_vol
 * cap_edges_total; a run needs cap_events and cap_edges of them (its own caps). */
int vg_batch_run(vg_run_fn run, int n_runs, int ny, int n_p, double t0, const double *Y0, int mode0,
                 double *P, const vg_options *opt, double *scratch, const vg_stroke *stroke_cfg,
                 vg_stroke *strokes, double *y_end, vg_batch_result *res, int cap_events, int cap_events_total,
                 double *ev_t, int *ev_from, int *ev_to, int *ev_guard, int cap_edges, int cap_edges_total,
                 double *edge_vol);

#ifdef __cplusplus
}
#endif
#endif /* VG_BATCH_H */
