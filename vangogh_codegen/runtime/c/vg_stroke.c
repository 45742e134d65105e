/* vg_stroke.c: see vg_stroke.h. */
#include "vg_stroke.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

void vg_stroke_reset(vg_stroke *s)
{
    s->n = 0;
    s->t_first = s->len_first = s->area_first = s->vol_first = NAN;
    s->t_last = s->len_last = s->area_last = s->vol_last = NAN;
    s->in_hard = 0;
    s->n_bounds = 0;
    s->s0 = s->s_end = s->vol_end = NAN;
    s->n_edges = 0;
    s->overflow = 0;
    s->nonmonotonic = 0;
    s->have_pending = s->have_prev = s->prev_bound = 0;
    s->pending_mode = s->prev_mode = 0;
    s->b_len = s->b_vol = s->delta = 0.0;
}

void vg_stroke_attach(vg_stroke *s, vg_output *out)
{
    vg_stroke_reset(s);
    s->states[0] = s->i_len;
    s->states[1] = s->i_area;
    s->states[2] = s->i_vol;
    out->on_sample = vg_stroke_sample;
    out->sample_user = s;
    out->n_sample_states = 3;
    out->sample_states = s->states;
}

static int contact(const vg_stroke *s, int mode)
{
    return mode >= 0 && mode < 32 && ((s->contact_mask >> mode) & 1u);
}

/* The edge x_i = s0 + i delta (x_1 = s0 + bin, as NumPy's arange fills). */
static double edge(const vg_stroke *s, int i)
{
    return i == 0 ? s->s0 : i == 1 ? s->s0 + s->bin : s->s0 + (double)i * s->delta;
}

/* A contact-bound point (len, vol), in order: every pending edge below len is interpolated on the
 * segment from the previous bound point (np.interp: j the last point with x[j] <= edge). */
static void bound_point(vg_stroke *s, double len, double vol)
{
    if (!isfinite(len) || !isfinite(vol)) return;  /* outputs.py drops non-finite points */
    if (s->n_bounds == 0) {
        s->s0 = len;
        s->delta = (len + s->bin) - len;
    } else {
        if (len < s->b_len) s->nonmonotonic = 1;
        for (;;) {
            const double x = edge(s, s->n_edges);
            double r;
            if (!(x < len)) break;
            if (s->n_edges >= s->cap_edges) {
                s->overflow = 1;
                break;
            }
            if (s->b_len == x) {
                r = s->b_vol;
            } else {
                const double slope = (vol - s->b_vol) / (len - s->b_len);
                r = slope * (x - s->b_len) + s->b_vol;
                if (isnan(r)) {
                    r = slope * (x - len) + vol;
                    if (isnan(r) && s->b_vol == vol) r = s->b_vol;
                }
            }
            s->edge_vol[s->n_edges++] = r;
        }
    }
    s->n_bounds++;
    s->b_len = len;
    s->b_vol = vol;
    s->s_end = len;
    s->vol_end = vol;
}

/* A sample that will not be replaced any more (v: t, len, area, vol). */
static void final_sample(vg_stroke *s, const double *v, int mode)
{
    if (s->n == 0) {
        s->t_first = v[0];
        s->len_first = v[1];
        s->area_first = v[2];
        s->vol_first = v[3];
    }
    s->n++;
    s->t_last = v[0];
    s->len_last = v[1];
    s->area_last = v[2];
    s->vol_last = v[3];
    if (mode == s->hard_mode) s->in_hard = 1;
    if (s->have_prev) {
        /* the interval from the previous sample is in contact when both ends are */
        const int in = contact(s, s->prev_mode) && contact(s, mode);
        if (s->prev_bound || in) bound_point(s, s->prev[1], s->prev[3]);
        s->prev_bound = in;
    }
    memcpy(s->prev, v, sizeof s->prev);
    s->prev_mode = mode;
    s->have_prev = 1;
}

void vg_stroke_sample(void *user, double t, const double *y, int mode, int replace)
{
    vg_stroke *s = (vg_stroke *)user;
    if (s->have_pending && !replace) final_sample(s, s->pending, s->pending_mode);
    s->pending[0] = t;
    s->pending[1] = y[s->i_len];
    s->pending[2] = y[s->i_area];
    s->pending[3] = y[s->i_vol];
    s->pending_mode = mode;
    s->have_pending = 1;
}

void vg_stroke_finish(vg_stroke *s)
{
    if (s->have_pending) final_sample(s, s->pending, s->pending_mode);
    s->have_pending = 0;
    if (s->have_prev && s->prev_bound) bound_point(s, s->prev[1], s->prev[3]);
    s->prev_bound = 0;
}

#define ABI_FIELD(f) {"vg_stroke." #f, (long)offsetof(vg_stroke, f), (long)sizeof(((vg_stroke *)0)->f)}

const vg_abi_entry *vg_stroke_abi(void)
{
    static const vg_abi_entry table[] = {
        {"vg_stroke", 0L, (long)sizeof(vg_stroke)},
        ABI_FIELD(i_len),
        ABI_FIELD(i_area),
        ABI_FIELD(i_vol),
        ABI_FIELD(contact_mask),
        ABI_FIELD(hard_mode),
        ABI_FIELD(bin),
        ABI_FIELD(cap_edges),
        ABI_FIELD(edge_vol),
        ABI_FIELD(n),
        ABI_FIELD(t_first),
        ABI_FIELD(len_first),
        ABI_FIELD(area_first),
        ABI_FIELD(vol_first),
        ABI_FIELD(t_last),
        ABI_FIELD(len_last),
        ABI_FIELD(area_last),
        ABI_FIELD(vol_last),
        ABI_FIELD(in_hard),
        ABI_FIELD(n_bounds),
        ABI_FIELD(s0),
        ABI_FIELD(s_end),
        ABI_FIELD(vol_end),
        ABI_FIELD(n_edges),
        ABI_FIELD(overflow),
        ABI_FIELD(nonmonotonic),
        ABI_FIELD(have_pending),
        ABI_FIELD(pending_mode),
        ABI_FIELD(have_prev),
        ABI_FIELD(prev_mode),
        ABI_FIELD(prev_bound),
        ABI_FIELD(pending),
        ABI_FIELD(prev),
        ABI_FIELD(b_len),
        ABI_FIELD(b_vol),
        ABI_FIELD(delta),
        ABI_FIELD(states),
        {NULL, 0L, 0L},
    };
    return table;
}
