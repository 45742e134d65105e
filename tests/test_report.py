"""Tests of the result/report layer on hand-made series (no simulator, no SymPy, no C)."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from vangogh_codegen.report import (
    OUTPUT_KEYS,
    PHASES,
    SERIES_FIELDS,
    TERMINAL_PHASES,
    Event,
    SimulationResult,
    compute_outputs,
    csv_column_name,
    phase_index,
    phase_name,
    series_from_columns,
)

CM, ML = 1e-2, 1e-6  # m per cm, m^3 per mL (hand conversions, independent of units.py)


# ----------------------------------------------------------------------------------------------
# Synthetic runs
# ----------------------------------------------------------------------------------------------


def _contact_series(t, phase, vy, sw, vdot, V, **extra):
    """Series whose s_len/area integrate |v_y| and s_w |v_y| over contact samples."""
    contact = np.isin(phase, (1, 2, 3)).astype(float)
    # an interval counts when it starts in contact (the approach -> spring switch is a duplicate t)
    c_int = np.minimum(contact[1:], contact[:-1])
    s_len = np.concatenate([[0.0], np.cumsum(c_int * 0.5 * (np.abs(vy[1:]) + np.abs(vy[:-1])) * np.diff(t))])
    a_rate = np.nan_to_num(sw) * np.abs(vy)
    area = np.concatenate([[0.0], np.cumsum(c_int * 0.5 * (a_rate[1:] + a_rate[:-1]) * np.diff(t))])
    with np.errstate(divide="ignore", invalid="ignore"):
        phi = np.where(contact > 0, vdot / vy, np.nan)
    cols = dict(t=t, phase=phase, dy=vy, stroke_width=sw, Vdot=vdot, V=V, s_len=s_len, area=area, phi=phi)
    cols.update(extra)
    return series_from_columns(cols)


def uniform_run(v_y=5 * CM, t_approach=1.0, t_paint=5.0, sw=2 * CM, V_max=10 * ML, n=501):
    """Approach for 1 s, then 5 s of painting at constant v_y, width and deposition rate until dry."""
    ta = np.linspace(0.0, t_approach, 101)
    tp = np.linspace(t_approach, t_approach + t_paint, n)
    t = np.concatenate([ta, tp])  # t_approach appears twice: before and after the switch
    phase = np.concatenate([np.zeros(ta.size, int), np.ones(tp.size, int)])
    vdot = np.concatenate([np.zeros(ta.size), np.full(tp.size, V_max / t_paint)])
    V = np.concatenate([np.full(ta.size, V_max), V_max * (1 - (tp - t_approach) / t_paint)])
    vy = np.full(t.size, v_y)
    s = _contact_series(t, phase, vy, np.where(phase != 0, sw, np.nan), vdot, V, y=0.0)
    s["y"] = s["s_len"]  # the stroke runs from y = 0 to y = 25 cm
    events = [Event.start(0.0, "approach"), Event("spring", t_approach, "approach", 0),
              Event("dry", t_approach + t_paint, "spring", 2)]
    return SimulationResult(series=s, events=events, status="dry", V_max=V_max, scenario_name="uniform",
                            params={"x_c": 0.408, "L_b": 0.05, "a": 0.025, "h": 0.01, "V_max": V_max})


def approach_only_run():
    t = np.linspace(0.0, 2.0, 50)
    s = series_from_columns(dict(t=t, phase=0, x=0.2 + 0.01 * t, y=-0.3 + 0.02 * t, dy=0.02, V=12.8 * ML,
                                 s_len=0.0, area=0.0, Vdot=0.0, stroke_width=np.nan, phi=np.nan))
    return SimulationResult(series=s, events=[Event.start(0.0)], status="t_max", V_max=12.8 * ML,
                            message="t_max = 2 s reached before the brush was dry", scenario_name="miss")


def realistic_run(q_control=False, eta=2e-4, t_end=12.0, dt=1e-3):
    """A plausible run built from the MODEL.md paint equations with prescribed kinematics.

    Approach until the tip touches, then the deformation grows at 1 cm/s up to the hard point while
    the brush slides along +y; without control v_y = 6 cm/s, with 'quality control' v_y is set so
    that phi stays at its initial value (capped to [1, 6] cm/s, cf. Fig. 5.31).
    """
    L_b, b_w, V_max, a, h, x_c = 0.05, 0.016, 12.8 * ML, 0.025, 0.01, 0.408
    k1, k2, b2, alpha, mu, zmin, zmax, bmin, bmax = 40.0, 50.0, 100.0, 5.0, 20.0, 1.0, 1.5, 0.3, 1.0
    d_hard = L_b - h
    rows = []
    t, x, y, V, s_len, area = 0.0, x_c - L_b - 0.03, -0.25, V_max, 0.0, 0.0
    phase, events = 0, [Event.start(0.0)]
    phi0 = None
    while t < t_end:
        delta = x + L_b - x_c
        gV = 1 - V / V_max
        sigma = (mu - alpha) * gV + alpha
        beta = (bmin - bmax) * gV + bmax
        contact = phase > 0
        if not contact:
            dx, vy = 0.1, 0.04
        else:
            dx = 0.01 if delta < d_hard else 0.0
            vy = 0.06
        z = (zmax - zmin) * max(delta, 0) / L_b + zmin if contact else np.nan
        sw = b_w * z if contact else np.nan
        vdot = sw * eta * beta if contact else 0.0
        if contact and q_control:
            phi0 = phi0 or vdot / 0.06
            vy = min(max(vdot / phi0, 0.01), 0.06)
        Fs = k1 * max(delta, 0) if contact else 0.0
        Fn = k2 * (delta - a) + b2 * dx if contact and delta >= a else 0.0
        rows.append(dict(t=t, phase=phase, x=x, y=y, dx=dx, dy=vy, deformation=delta, F_spring=Fs,
                         F_snubber=Fn, F_brush=Fs + Fn, F_friction=sigma * vy if contact else 0.0,
                         lambda_=(Fs + Fn) if phase == 3 else 0.0, V=V, Vdot=vdot, sigma=sigma, beta=beta,
                         z=z, stroke_width=sw, phi=vdot / vy if contact else np.nan, s_len=s_len, area=area,
                         vy_d=0.06 if contact else np.nan, rate_d=0.01 if contact else np.nan))
        if V <= 0:
            events.append(Event("dry", t, PHASES[phase], 9))
            break
        x = min(x + dx * dt, x_c - h)
        y += vy * dt
        if contact:
            V = max(V - vdot * dt, 0.0)
            s_len += abs(vy) * dt
            area += sw * abs(vy) * dt
        t += dt
        delta = x + L_b - x_c
        new = phase
        if phase == 0 and delta >= 0:
            new = 1
        elif phase == 1 and delta >= a:
            new = 2
        elif phase == 2 and delta >= d_hard - 1e-12:
            new = 3
        if new != phase:
            events.append(Event(PHASES[new], t, PHASES[phase], new))
            phase = new
    s = series_from_columns({k: np.array([r[k] for r in rows]) for k in rows[0]})
    status = "dry" if events[-1].phase == "dry" else "t_max"
    return SimulationResult(series=s, events=events, status=status, V_max=V_max,
                            scenario_name="quality control" if q_control else "no control",
                            params={"x_c": x_c, "L_b": L_b, "a": a, "h": h, "b_w": b_w, "eta": eta},
                            stats={"steps": len(rows), "rejected": 0, "flow_evals": 0, "wall_time_s": 0.0})


# ----------------------------------------------------------------------------------------------
# Phases, construction
# ----------------------------------------------------------------------------------------------


def test_phase_names():
    assert PHASES == ("approach", "spring", "snubber", "hard")
    assert TERMINAL_PHASES == {-1: "dry", -2: "singular", -3: "collision"}
    for i, name in list(enumerate(PHASES)) + list(TERMINAL_PHASES.items()):
        assert phase_name(i) == name and phase_index(name) == i
    with pytest.raises(ValueError, match="phase index 7"):
        phase_name(7)


def test_series_dtype_and_validation():
    r = uniform_run()
    assert all(r.series.dtype[f] == np.float64 for f in SERIES_FIELDS)
    with pytest.raises(ValueError, match="status"):
        SimulationResult(series=r.series, events=r.events, status="finished")
    with pytest.raises(ValueError, match="lacks the fields"):
        SimulationResult(series=np.zeros(3, dtype=[("t", float)]), events=[], status="dry")
    with pytest.raises(ValueError, match="unknown series fields"):
        series_from_columns({"t": [0.0], "speed": [1.0]})


def test_phase_intervals_and_flags():
    r = uniform_run()
    assert [p for p, _, _ in r.phase_intervals()] == ["approach", "spring"]
    assert r.ok and not r.reached_hard_point
    assert r.initial_phase == "approach"
    assert realistic_run().reached_hard_point


# ----------------------------------------------------------------------------------------------
# Outputs against hand-computed numbers
# ----------------------------------------------------------------------------------------------


def test_uniform_stroke_outputs():
    r = uniform_run()  # 5 cm/s for 5 s, 2 cm wide, 10 mL, after a 1 s approach
    o = compute_outputs(r.series, r.events, r.V_max)
    assert set(o) == set(OUTPUT_KEYS)
    assert o["total_time_s"] == pytest.approx(6.0)
    assert o["stroke_length_cm"] == pytest.approx(25.0)
    assert o["average_painting_speed_cm_s"] == pytest.approx(25.0 / 6.0)
    assert o["paint_area_cm2"] == pytest.approx(50.0)
    assert o["paint_consumption_cm2_per_mL"] == pytest.approx(5.0)
    assert o["paint_quality_mL_per_cm"] == pytest.approx(0.4)
    assert o["paint_quality_cv"] == pytest.approx(0.0, abs=1e-12)
    assert o["reached_hard_point"] is False
    assert o["t_contact_s"] == pytest.approx(1.0)
    assert o["t_hard_point_s"] is None
    assert o["t_dry_s"] == pytest.approx(6.0)
    assert r.outputs["reached_hard_point"] is False and r.outputs is r.outputs  # cached


def test_table_5_1_average_speed():
    # Table 5.1, eta = 0.2: 25.00 cm in 5.98 s -> 4.18 cm/s
    r = uniform_run(v_y=25 * CM / 5.98, t_approach=1e-9, t_paint=5.98)
    assert r.outputs["average_painting_speed_cm_s"] == pytest.approx(25.0 / 5.98, rel=1e-6)
    assert round(r.outputs["average_painting_speed_cm_s"], 2) == 4.18


def test_decaying_stroke_has_positive_cv():
    t = np.linspace(0.0, 5.0, 501)
    V_max, k = 12.8 * ML, 0.5
    vdot = V_max * k * np.exp(-k * t)  # paint flows out exponentially, constant speed and width
    s = _contact_series(t, np.ones(t.size, int), np.full(t.size, 6 * CM), np.full(t.size, 2 * CM),
                        vdot, V_max * np.exp(-k * t))
    r = SimulationResult(series=s, events=[Event.start(0.0, "spring")], status="t_max", V_max=V_max)
    o = r.outputs
    assert o["t_contact_s"] == 0.0  # started in contact
    assert o["stroke_length_cm"] == pytest.approx(30.0)
    assert o["paint_quality_mL_per_cm"] == pytest.approx(12.8 * (1 - math.exp(-2.5)) / 30.0)
    # phi = vdot / v_y, uniform weight in time = in length: CV of exp(-k t) on [0, 5]
    f = np.exp(-k * t)
    mean = np.trapezoid(f, t) / 5.0
    cv = math.sqrt(np.trapezoid((f - mean) ** 2, t) / 5.0) / mean
    assert o["paint_quality_cv"] == pytest.approx(cv, rel=1e-3)
    assert o["paint_quality_cv"] > 0.3
    assert o["t_dry_s"] is None and r.status == "t_max"


def test_cv_is_weighted_by_stroke_length_not_time():
    # 10 cm at 5 cm/s (2 s) with phi = 0.2 mL/cm, then 10 cm at 2.5 cm/s (4 s) with phi = 0.4 mL/cm:
    # by length the mean is 0.3 and the std 0.1 (CV 1/3); by time it would be 0.333 and CV 0.354.
    t1, t2 = np.linspace(0, 2, 201), np.linspace(2, 6, 401)
    t = np.concatenate([t1, t2])
    vy = np.concatenate([np.full(t1.size, 5 * CM), np.full(t2.size, 2.5 * CM)])
    phi = np.concatenate([np.full(t1.size, 0.2), np.full(t2.size, 0.4)]) * ML / CM
    vdot = phi * vy
    V = 10 * ML - np.concatenate([vdot[: t1.size] * t1, vdot[0] * 2 + vdot[-1] * (t2 - 2)])
    s = _contact_series(t, np.ones(t.size, int), vy, np.full(t.size, 2 * CM), vdot, V)
    o = compute_outputs(s, [Event.start(0.0, "spring")], 10 * ML)
    assert o["stroke_length_cm"] == pytest.approx(20.0)
    assert o["paint_quality_mL_per_cm"] == pytest.approx((2 + 4) / 20.0)  # 6 mL over 20 cm
    assert o["paint_quality_cv"] == pytest.approx(1.0 / 3.0, rel=1e-9)


def test_hard_point_time_and_flag():
    r = realistic_run()
    o = r.outputs
    assert o["reached_hard_point"] is True
    assert 0 < o["t_contact_s"] < o["t_hard_point_s"] < o["t_dry_s"] == pytest.approx(o["total_time_s"])
    assert r.status == "dry"


# ----------------------------------------------------------------------------------------------
# JSON and files
# ----------------------------------------------------------------------------------------------


def test_json_nulls_and_message_when_nothing_painted():
    r = approach_only_run()
    d = r.to_json_dict()
    text = json.dumps(d, allow_nan=False)  # raises on NaN/inf
    assert "NaN" not in text
    assert d["stroke_length_cm"] == 0.0 and d["paint_area_cm2"] == 0.0
    assert d["average_painting_speed_cm_s"] is None
    assert d["paint_quality_mL_per_cm"] is None and d["paint_quality_cv"] is None
    assert d["t_contact_s"] is None and d["t_hard_point_s"] is None and d["t_dry_s"] is None
    assert d["reached_hard_point"] is False and d["status"] == "t_max"
    assert "no contact" in d["message"] and "t_max" in d["message"] and "\n" not in d["message"]
    assert d["events"] == [{"phase": "approach", "t": 0.0}]


def test_json_without_v_max_has_nulls_not_nan():
    r = uniform_run()
    r2 = SimulationResult(series=r.series, events=r.events, status="dry")  # V_max unknown
    d = r2.to_json_dict()
    json.dumps(d, allow_nan=False)
    assert d["paint_consumption_cm2_per_mL"] is None and d["paint_quality_mL_per_cm"] is None
    assert "V_max" in d["message"]
    assert d["stroke_length_cm"] == pytest.approx(25.0)


def test_json_fine_run():
    d = uniform_run().to_json_dict()
    json.dumps(d, allow_nan=False)
    assert d["message"] == "" and d["status"] == "dry"
    assert [e["phase"] for e in d["events"]] == ["approach", "spring", "dry"]
    assert all(k in d for k in OUTPUT_KEYS)


def test_write_files(tmp_path):
    r = uniform_run()
    paths = r.write(tmp_path / "run")
    with paths["timeseries"].open() as fh:
        rows = list(csv.reader(fh))
    header = rows[0]
    assert header[:2] == ["t_s", "phase"]
    for col in ("x_m", "y_m", "dx_m_s", "F_brush_N", "lambda_N", "V_m3", "Vdot_m3_s", "sigma_N_s_m",
                "phi_m3_m", "stroke_width_m", "s_len_m", "area_m2", "beta", "z", "E_kin_J", "tau1_N_m"):
        assert col in header, col
    assert len(header) == len(SERIES_FIELDS) == len(set(header))
    assert header == [csv_column_name(f) for f in SERIES_FIELDS]
    assert len(rows) == 1 + len(r.series)
    i_phase = header.index("phase")
    assert rows[1][i_phase] == "approach" and rows[-1][i_phase] == "spring"
    assert float(rows[-1][header.index("s_len_m")]) == pytest.approx(0.25)
    out = json.loads(paths["outputs"].read_text())
    assert out["stroke_length_cm"] == pytest.approx(25.0)
    with paths["events"].open() as fh:
        ev = list(csv.reader(fh))
    assert ev[0] == ["index", "t_s", "phase", "from_phase", "guard"]
    assert [row[2] for row in ev[1:]] == ["approach", "spring", "dry"]
    assert ev[1][3] == "start"


# ----------------------------------------------------------------------------------------------
# Figures and canvas
# ----------------------------------------------------------------------------------------------


def _png_size(path):
    from PIL import Image

    with Image.open(path) as im:
        return im.size


def test_plot_run_writes_pngs(tmp_path):
    from vangogh_codegen.report.plots import FIGURES, plot_run

    paths = plot_run(realistic_run(), tmp_path / "figs")
    assert [p.name for p in paths] == list(FIGURES)
    assert "fig_position.png" in FIGURES and "fig_quality.png" in FIGURES
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000
    # a run that never touched plots as well
    assert len(plot_run(approach_only_run(), tmp_path / "miss")) == len(FIGURES)


def test_plot_comparison(tmp_path):
    from vangogh_codegen.report.plots import plot_comparison

    runs = {f"η = {e:.1f}": realistic_run(eta=e * 1e-3) for e in (0.2, 0.3, 0.4)}
    p = plot_comparison(runs, "V", tmp_path / "cmp_volume.png")
    assert p.exists() and _png_size(p)[0] > 300
    p2 = plot_comparison({"no control": realistic_run(), "control": realistic_run(q_control=True)},
                         "quality", tmp_path / "cmp_quality.png", x_axis="s_len")
    assert p2.exists()
    with pytest.raises(ValueError, match="unknown quantity"):
        plot_comparison(runs, "colour", tmp_path / "x.png")


def test_render_stroke_size(tmp_path):
    from vangogh_codegen.report import canvas

    r = uniform_run()  # 25 cm long (y from 0 to 25 cm), 2 cm wide
    for ppm in (10, 4):
        p = canvas.render_stroke(r, tmp_path / f"stroke_{ppm}.png", px_per_mm=ppm)
        raster_w = math.ceil(ppm * (20 + 2 * canvas.CANVAS_MARGIN_MM))
        raster_h = math.ceil(ppm * (250 + 2 * canvas.CANVAS_MARGIN_MM))
        expected = (canvas.MARGIN_LEFT + raster_w + canvas.MARGIN_RIGHT,
                    canvas.MARGIN_TOP + raster_h + canvas.MARGIN_BOTTOM)
        assert _png_size(p) == expected == canvas.stroke_image_size(r, ppm)
    # paint in the middle of the stroke, bare canvas in the margin
    from PIL import Image

    img = np.asarray(Image.open(tmp_path / "stroke_10.png").convert("RGB"), dtype=float) / 255
    cx = canvas.MARGIN_LEFT + raster_w // 2
    cy = canvas.MARGIN_TOP + raster_h // 2
    assert img[cy, cx].sum() < 2.0  # blue paint
    assert img[cy, canvas.MARGIN_LEFT + 5].min() > 0.85  # off-white canvas
    with pytest.raises(ValueError, match="px_per_mm"):
        canvas.render_stroke(r, tmp_path / "bad.png", px_per_mm=0)


def test_render_stroke_density_is_conserved():
    from vangogh_codegen.report import canvas

    r = uniform_run()
    st = canvas._stroke(r, 10e3)
    row_h_cm = 0.01  # 0.1 mm rows at 10 px/mm
    paint_mL = np.sum(st.density * (st.width / CM) * row_h_cm)
    assert paint_mL == pytest.approx(10.0, rel=1e-6)  # all 10 mL are on the canvas
    inner = st.density[st.width > 0][5:-5]
    assert np.allclose(inner, 0.2)  # 2 mL/s / (2 cm * 5 cm/s) = 0.2 mL/cm^2


def test_render_side_by_side(tmp_path):
    from vangogh_codegen.report import canvas

    runs = {"without quality control": realistic_run(), "with quality control": realistic_run(q_control=True)}
    p = canvas.render_side_by_side(runs, tmp_path / "pair.png", px_per_mm=5)
    assert _png_size(p) == canvas.stroke_image_size(runs, 5)
    p2 = canvas.render_stroke(approach_only_run(), tmp_path / "blank.png", px_per_mm=5)
    assert p2.exists()


def test_terminal_last_sample_closes_the_stroke():
    from vangogh_codegen.report import canvas

    r = uniform_run()
    r.series["phase"][-1] = -1  # the simulator may record the last sample as 'dry'
    r.invalidate()
    assert r.outputs["paint_quality_cv"] == pytest.approx(0.0, abs=1e-12)
    assert r.phase_names()[-1] == "dry"
    st = canvas._stroke(r, 10e3)
    assert np.sum(st.density * (st.width / CM) * 0.01) == pytest.approx(10.0, rel=1e-6)


# ----------------------------------------------------------------------------------------------
# The result's parameters and repr
# ----------------------------------------------------------------------------------------------


def test_result_parameters_read_params():
    """V_max, x_canvas and brush_length are read from params (layout names); the keywords fill them."""
    from vangogh_codegen.model import painting_layout
    from vangogh_codegen.results.result import RESULT_PARAMETERS

    assert set(RESULT_PARAMETERS) <= set(painting_layout().parameter_names)
    r = uniform_run()
    assert (r.V_max, r.x_canvas, r.brush_length) == (10 * ML, 0.408, 0.05)
    r.params["x_c"] = 0.5
    assert r.x_canvas == 0.5  # one value, not a copy
    s = r.series
    r2 = SimulationResult(series=s, events=r.events, status="dry", V_max=1e-5, x_canvas=0.4, brush_length=0.06,
                          params={"L_b": 0.05, "a": 0.02})
    assert r2.params == {"L_b": 0.06, "a": 0.02, "V_max": 1e-5, "x_c": 0.4}
    assert r2.param("a") == 0.02 and r2.param("h") is None
    r3 = SimulationResult(series=s, events=r.events, status="dry")
    assert math.isnan(r3.V_max) and r3.x_canvas is None and r3.brush_length is None and r3.params == {}


def test_result_repr_is_short():
    r = realistic_run()
    text = repr(r)
    assert len(text) < 300 and "no control" in text and "approach > spring > snubber > hard > dry" in text
    many = [Event.start(0.0)] + [Event(PHASES[i % 2], 0.1 * i, PHASES[1 - i % 2], 0) for i in range(1, 200)]
    r2 = SimulationResult(series=r.series, events=many, status="t_max")
    assert len(repr(r2)) < 300 and "more" in repr(r2)


def test_result_is_one_class_everywhere():
    """``vangogh_codegen.SimulationResult`` and the report's re-exports are the results' own."""
    import vangogh_codegen
    from vangogh_codegen import report, results

    assert vangogh_codegen.SimulationResult is results.SimulationResult is report.SimulationResult
    assert report.Event is results.Event and report.compute_outputs is results.compute_outputs
