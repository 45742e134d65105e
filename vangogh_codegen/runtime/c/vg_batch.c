/* vg_batch.c: see vg_batch.h. */
#include "vg_batch.h"

#include <stddef.h>
#include <string.h>

int vg_batch_run(vg_run_fn run, int n_runs, int ny, int n_p, double t0, const double *Y0, int mode0,
                 double *P, const vg_options *opt, double *scratch, const vg_stroke *stroke_cfg,
                 vg_stroke *strokes, double *y_end, vg_batch_result *res, int cap_events, int cap_events_total,
                 double *ev_t, int *ev_from, int *ev_to, int *ev_guard, int cap_edges, int cap_edges_total,
                 double *edge_vol)
{
    int i, ev_used = 0, edges_used = 0;
    if (!run || n_runs < 0 || ny < 1 || ny > VG_MAX_NY || n_p < 0 || !Y0 || !P || !opt || !scratch || !stroke_cfg
        || !strokes || !y_end || !res || cap_events < 0 || cap_edges < 0 || !ev_t || !ev_from || !ev_to
        || !ev_guard || !edge_vol)
        return -1;
    for (i = 0; i < n_runs; ++i) {
        vg_output out;
        vg_stroke *st = &strokes[i];
        vg_batch_result *r = &res[i];
        if (cap_events_total - ev_used < cap_events || cap_edges_total - edges_used < cap_edges) break;
        memset(&out, 0, sizeof out);  /* every optional field off (NULL / 0) */
        out.cap_samples = 1;
        out.rows = scratch;
        out.discard_samples = 1;
        out.cap_events = cap_events;
        out.ev_t = ev_t + ev_used;
        out.ev_from = ev_from + ev_used;
        out.ev_to = ev_to + ev_used;
        out.ev_guard = ev_guard + ev_used;
        *st = *stroke_cfg;
        st->cap_edges = cap_edges;
        st->edge_vol = edge_vol + edges_used;
        vg_stroke_attach(st, &out);
        r->status = run(t0, Y0 + (size_t)i * (size_t)ny, mode0, P + (size_t)i * (size_t)n_p, opt, &out);
        vg_stroke_finish(st);
        r->final_mode = out.final_mode;
        r->n_events = out.n_events;
        r->ev_offset = ev_used;
        r->n_samples = out.n_samples;
        r->n_decimations = out.n_decimations;
        r->n_steps = out.n_steps;
        r->n_rejected = out.n_rejected;
        r->n_flow_evals = out.n_flow_evals;
        r->t_end = out.t_end;
        r->dt_out_end = out.dt_out_end;
        memcpy(y_end + (size_t)i * (size_t)ny, out.y_end, (size_t)ny * sizeof(double));
        ev_used += out.n_events > 0 ? out.n_events : 0;
        edges_used += st->n_edges;
    }
    return i;
}

#define ABI_FIELD(f) {"vg_batch_result." #f, (long)offsetof(vg_batch_result, f), \
                      (long)sizeof(((vg_batch_result *)0)->f)}

const vg_abi_entry *vg_batch_abi(void)
{
    static const vg_abi_entry table[] = {
        {"vg_batch_result", 0L, (long)sizeof(vg_batch_result)},
        ABI_FIELD(status),
        ABI_FIELD(final_mode),
        ABI_FIELD(n_events),
        ABI_FIELD(ev_offset),
        ABI_FIELD(n_samples),
        ABI_FIELD(n_decimations),
        ABI_FIELD(n_steps),
        ABI_FIELD(n_rejected),
        ABI_FIELD(n_flow_evals),
        ABI_FIELD(t_end),
        ABI_FIELD(dt_out_end),
        {NULL, 0L, 0L},
    };
    return table;
}
