"""The scenario keys: one table, :data:`KEYS`, of every key a scenario file or override may set.

Each :class:`Key` holds its name (``section.key``), the thesis unit it is written in, its converter to
SI, the allowed range (constants or other keys: ``brush.a`` in ``(0, brush.length - brush.h)``), the
range the thesis studied (outside it warns), its default and its doc. Parsing, validation,
``Scenario.to_toml`` and ``vangogh presets --keys`` all read this table.

Defaults: the selectors ``arm.robot`` (Table 4.5), ``brush.size`` (Table 4.1) and ``brush.type``
(Table 4.2) fill in the values of their table row (``brush.h`` = L/5 and ``brush.a`` = L/2 of the
brush length); a key set explicitly always wins over its selector. Every other key defaults to the
SI dataclass default of ``params.py`` (the thesis's chapter 5 base run), converted to thesis units.

A key's ``target`` names the typed-view dataclass field it fills (``"brush_type.k1"``); a key without
a target fills none and reaches the model only by its name, through :meth:`Scenario.values_si`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, fields
from typing import Any, Callable, Iterable, Mapping

from vangogh_codegen.model.controller import (OBSERVER_APPROACH_DEFAULT_HZ, OBSERVER_DEFAULT_HZ, RATE_DEFAULT_HZ,
                                              RATE_MIN_HZ)
from vangogh_codegen.model.layout import BRUSH_ANGLE_MAX_DEG, HARD_POINT_KINDS, WIDTH_READINGS, kind_keys
from vangogh_codegen.model.naming import ARM_KINDS, DEFAULT_KIND
from vangogh_codegen.units import UNITS, from_si

from .params import (
    ARMS,
    A_FRACTION,
    BRUSH_SIZES,
    BRUSH_TYPES,
    H_FRACTION,
    LINK_MODELS,
)
from .key_type import _FIELD_DEFAULT, GROUPS, UNSET, Key, is_unset  # noqa: F401 (re-exported)
from .ranges import Interval
from .reach import CANVAS_OFF_START as _CANVAS_OFF_START
from .text import ScenarioError, num_text, show, suggest


# ----------------------------------------------------------------------------------------------
# The key table
# ----------------------------------------------------------------------------------------------

def _iv(*specs: str | tuple[str, str]) -> tuple[Interval, ...]:
    return tuple(Interval.parse(s) if isinstance(s, str) else Interval.parse(*s) for s in specs)


def _num(name: str, unit: str, target: str | None, allowed: tuple[Interval, ...], doc: str, **kw: Any) -> Key:
    return Key(name=name, kind="float", target=target, doc=doc, unit=unit, allowed=allowed, **kw)


def _flag(name: str, target: str | None, doc: str, **kw: Any) -> Key:
    return Key(name=name, kind="bool", target=target, doc=doc, **kw)


def _choice(name: str, target: str | None, choices: Iterable[str], doc: str, **kw: Any) -> Key:
    return Key(name=name, kind="choice", target=target, doc=doc, choices=tuple(choices), **kw)


#: The selector tables: arm.robot -> Table 4.5, brush.size -> Table 4.1, brush.type -> Table 4.2.
_TABLES: dict[str, Mapping[str, Any]] = {"arm": ARMS, "size": BRUSH_SIZES, "type": BRUSH_TYPES}


def _row(table: str, selector: str, pick: Callable[[Any], float], unit: str) -> Callable:
    """Default from the selector's table row, in the key's thesis unit."""

    def default(values: Mapping[str, Any]) -> float:
        return from_si(float(pick(_TABLES[table][values[selector]])), unit)

    return default


_POS = _iv("(0, inf)")
_NONNEG = _iv("[0, inf)")
_ANY: tuple[Interval, ...] = ()


def _required(kinds: str) -> dict[str, Any]:
    return dict(default=UNSET, default_doc=f"unset; required by arm.kind = {kinds}")


def _required_by(name: str) -> dict[str, Any]:
    """Unset by default, required by the arm kinds whose layout reads ``name``."""
    return _required(" or ".join(json.dumps(k) for k, names in kind_keys().items() if name in names))


def _spatial_keys(section: str) -> tuple[Key, ...]:
    """The keys only the spatial arm (``spatial3``) reads: its links' other principal inertias and its
    base's, its base joint, the path follower and the stroke's path (docs/MODEL.md 1.1, 6)."""
    if section == "robot":
        return _joint_keys("robot", range(0, 1))
    docs = {"arm.Ix1": "inertia of link 1 about its own axis", "arm.Ix2": "inertia of link 2 about its own axis",
            "arm.Iy1": "inertia of link 1 about its third principal axis (I1 for a rod)",
            "arm.Iy2": "inertia of link 2 about its third principal axis (I2 for a rod)",
            "arm.I0": "inertia of the base (turntable) about the vertical axis"}
    if section == "arm":
        return tuple(_num(n, "kg m^2", None, _NONNEG, doc + " (spatial arm)", **_required_by(n)) for n, doc in docs.items())
    P = "control.path"
    gains = {f"{P}.kp": ("1/s^2", "cross-track (and approach hold) proportional gain"),
             f"{P}.kd": ("1/s", "cross-track (and approach hold) derivative gain"),
             f"{P}.ku": ("1/s", "the path parameter's pull towards the tip's closest point")}
    return (
        _flag(f"{P}.enabled", None, "path follower on: in-plane computed torque, cross-track and along-track "
              "loops (docs/MODEL.md 6)", **_required_by(f"{P}.enabled")),
        *(_num(n, unit, None, _NONNEG, doc, **_required_by(n)) for n, (unit, doc) in gains.items()),
        Key(name="stroke.path", kind="path", target=None, unit="cm", **_required_by("stroke.path"),
            doc="the stroke's path on the canvas: [y, z] points (y the height, z along the canvas), a C2 "
                "spline through them (docs/MODEL.md 6)"),
    )


def _joint_keys(section: str, links: range) -> tuple[Key, ...]:
    """The keys of the joints and links in ``links`` beyond the thesis's two, in section ``section``:
    those the arm kinds with more joints read (their layouts, ``model.layout.kind_keys``), each with
    the doc of its link-1 twin."""
    out: list[Key] = []
    for i in links:
        req = _required_by(f"robot.q{i}" if section == "robot" else f"arm.L{i}")
        if section == "arm":
            out += [_num(f"arm.L{i}", "m", None, _POS, f"length of link {i}", **req),
                    _num(f"arm.m{i}", "kg", None, _POS, f"mass of link {i}", **req),
                    _num(f"arm.I{i}", "kg m^2", None, _NONNEG,
                         f"inertia of link {i} about its centre of mass (centre_of_mass only)", **req)]
        else:
            out += [_num(f"robot.tau{i}", "N m", None, _ANY, f"constant torque on joint {i}", **req),
                    _num(f"robot.tau_max{i}", "N m", None, _POS, f"torque limit of joint {i} (as robot.tau_max1)",
                         **req),
                    _num(f"robot.q{i}", "deg", None, _ANY, f"initial angle of joint {i}", **req),
                    _num(f"robot.dq{i}", "deg/s", None, _ANY, f"initial rate of joint {i}", **req)]
    return tuple(out)


#: the joints beyond the thesis's two that some arm kind has
_MORE_JOINTS = range(3, max(k.links for k in ARM_KINDS.values()) + 1)


def _arm(attr: str, unit: str, allowed: tuple[Interval, ...], doc: str) -> Key:
    return _num(f"arm.{attr}", unit, f"arm.{attr}", allowed, doc,
                default=_row("arm", "arm.robot", lambda r: getattr(r, attr), unit),
                default_doc="from arm.robot (Table 4.5)")


def _size(attr: str, unit: str, doc: str) -> Key:
    return _num(f"brush.{attr}", unit, f"brush_size.{attr}", _POS, doc,
                default=_row("size", "brush.size", lambda r: getattr(r, attr), unit),
                default_doc="from brush.size (Table 4.1)")


def _stiff(attr: str, i: int, unit: str, doc: str) -> Key:
    return _num(f"brush.{attr}", unit, f"brush_type.{attr}", _NONNEG, doc,
                default=_row("type", "brush.type", lambda r: r[i], unit),
                default_doc="from brush.type (Table 4.2)")


_D, _S, _Q, _A, _G = "control.deformation", "control.speed", "control.quality", "control.approach", "control.angle"

#: Every scenario key, in file order. The single source for parsing, validation, docs and listings.
KEYS: tuple[Key, ...] = (
    # [arm] (Table 4.5)
    _choice("arm.model", "arm.model", LINK_MODELS,
            "link model: masses at the link ends, or at mid-link with inertia (MODEL.md 1)",
            aliases=(("center_of_mass", "centre_of_mass"), ("com", "centre_of_mass"),
                     ("pointmass", "point_mass")), default="centre_of_mass"),
    _choice("arm.kind", "arm.kind", tuple(ARM_KINDS),
            "arm kind of the painting model: " + "; ".join(f"{k.name}, {k.doc}" for k in ARM_KINDS.values())
            + " (docs/MODEL.md)", default=DEFAULT_KIND),
    _choice("arm.robot", "arm.robot", tuple(ARMS), "Table 4.5 row that fills arm.L1 .. arm.I2",
            default="quanser"),
    _arm("L1", "m", _POS, "length of link 1"),
    _arm("L2", "m", _POS, "length of link 2"),
    _arm("m1", "kg", _POS, "mass of link 1"),
    _arm("m2", "kg", _POS, "mass of link 2"),
    _arm("I1", "kg m^2", _NONNEG, "inertia of link 1 about its centre of mass (centre_of_mass only)"),
    _arm("I2", "kg m^2", _NONNEG, "inertia of link 2 about its centre of mass (centre_of_mass only)"),
    *_joint_keys("arm", _MORE_JOINTS),
    *_spatial_keys("arm"),
    _num("arm.g0", "m/s^2", "arm.g0", _NONNEG, "gravity, along -y"),
    # [brush] (Tables 4.1, 4.2; 3.27-3.31)
    _choice("brush.size", "brush_size.name", tuple(BRUSH_SIZES),
            "Table 4.1 row that fills brush.length, width, thickness, capacity",
            aliases=(("large", "long"), ("small", "short")), default="long"),
    _choice("brush.type", "brush_type.name", tuple(BRUSH_TYPES),
            "Table 4.2 row that fills brush.k1, k2, b2", default="hard"),
    _size("length", "mm", "brush length L_b"),
    _size("width", "mm", "brush width b_w (stroke width s_w = b_w z)"),
    _size("thickness", "mm", "brush thickness (not used by the planar model)"),
    _size("capacity", "mL", "paint capacity V_max (initial paint volume)"),
    _stiff("k1", 0, "N/cm", "spring constant, F_spring = k1 delta"),
    _stiff("k2", 1, "N/cm", "snubber spring constant, F_snubber = k2 (delta - a) + b2 dx"),
    _stiff("b2", 2, "N s/cm", "snubber damper constant"),
    _num("brush.h", "mm", "brush_type.h", _iv("(0, brush.length)"),
         "hard part of the brush; the hard point is at deformation brush.length - brush.h",
         default=lambda v: v["brush.length"] * H_FRACTION, default_doc="brush.length / 5 (Table 4.2)"),
    _num("brush.a", "mm", "brush_type.a",
         _iv("(0, brush.length)",
             ("(0, brush.length - brush.h)", "the snubber must engage before the hard point")),
         "deformation at which the snubber engages",
         default=lambda v: v["brush.length"] * A_FRACTION, default_doc="brush.length / 2 (Table 4.2)"),
    _num("brush.z_min", "", "paint.z_min", _iv("[1, inf)"),
         "stroke width / brush width without deformation (3.28)"),
    _num("brush.z_max", "", "paint.z_max", _iv("[brush.z_min, inf)"),
         "stroke width / brush width at full deformation (3.28, thesis 5.1.4)"),
    _num("brush.beta_min", "", "paint.beta_min", _iv("(0, 1]"),
         "deposition factor of a dry brush (3.30, thesis 5.1.5)"),
    _num("brush.beta_max", "", "paint.beta_max", _iv("[brush.beta_min, inf)"),
         "deposition factor of a wet brush (3.30)"),
    _choice("brush.hard_point", None, HARD_POINT_KINDS,
            "the hard point's kind: held once reached, until the brush is dry (the thesis's model, 5.1.2), "
            "or one-sided, left when lambda would have to pull (docs/MODEL.md 2)", default="held"),
    _choice("brush.width_reading", None, WIDTH_READINGS,
            "g in the stroke width (3.29): delta / brush.length as printed, or delta / (length - h), "
            "z = z_max on the hard point as 5.1.4 says (docs/CALIBRATION.md 7)", default="length"),
    _num("brush.angle", "deg", None,
         _iv((f"[-{BRUSH_ANGLE_MAX_DEG:g}, {BRUSH_ANGLE_MAX_DEG:g}]",
              "the brush axis to the canvas normal: at 90 deg it would lie along the canvas, and the "
              "axial deformation model holds to 60 deg (docs/MODEL.md 8)")),
         "arm.kind = \"planar3\": the brush angle setpoint, the brush axis (the last link) to the canvas "
         "normal, counter-clockwise (0 = perpendicular, the thesis's brush)", default=0.0),
    # [canvas] (Table 4.3; docs/CALIBRATION.md 4)
    _num("canvas.x", "m", "canvas.x", (_CANVAS_OFF_START,),
         "canvas plane x = x_c (thesis 5.1.1: 29 cm / 8 cm from the brush tip in S1 / S2)"),
    _num("canvas.alpha", "N s/cm", "canvas.alpha", _iv("[0, canvas.mu]"),
         "minimum (wet-brush) viscous friction coefficient (3.26)",
         studied=(0.05, 0.2), studied_doc="Table 4.3; thesis 5.1.6 settles on 0.05-0.1"),
    _num("canvas.mu", "N s/cm", "canvas.mu", _NONNEG, "dry viscous friction coefficient (3.26)",
         studied=(0.1, 0.6), studied_doc="Table 4.3: 0.1-0.5; thesis 5.1.6 uses up to 0.6"),
    _num("canvas.eta", "mL/(mm s)", "canvas.eta", _NONNEG,
         "absorption coefficient, Vdot = s_w eta beta (3.31)",
         studied=(0.1, 0.6), studied_doc="Table 4.3"),
    # [robot] (Table 4.4, thesis 5.1.1)
    _num("robot.tau1", "N m", "robot.tau1", _ANY, "constant torque on joint 1",
         studied=(1.0, 5.0), studied_doc="Table 4.4"),
    _num("robot.tau2", "N m", "robot.tau2", _ANY, "constant torque on joint 2",
         studied=(1.0, 5.0), studied_doc="Table 4.4"),
    _num("robot.tau_max1", "N m", "robot.tau_max1", _POS,
         "torque limit of joint 1: the total torque (input + control) is saturated to +-tau_max1, "
         "the loops' integrators see the excess (anti-windup)",
         studied=(1.0, 5.0), studied_doc="Table 4.4: 1-5 N m"),
    _num("robot.tau_max2", "N m", "robot.tau_max2", _POS, "torque limit of joint 2 (as robot.tau_max1)",
         studied=(1.0, 5.0), studied_doc="Table 4.4: 1-5 N m"),
    _num("robot.damping", "N m s/rad", "robot.damping", _NONNEG,
         "joint viscous damping d (both joints)", studied=(0.5, 1.0), studied_doc="Table 4.4"),
    _num("robot.q1", "deg", "robot.q1", _ANY, "initial angle of joint 1"),
    _num("robot.q2", "deg", "robot.q2", _ANY, "initial angle of joint 2"),
    _num("robot.dq1", "deg/s", "robot.dq1", _ANY, "initial rate of joint 1"),
    _num("robot.dq2", "deg/s", "robot.dq2", _ANY, "initial rate of joint 2"),
    *_joint_keys("robot", _MORE_JOINTS),
    *_spatial_keys("robot"),
    # [control] (thesis 5.1.4, 5.2, 5.3; MODEL.md P 27-53)
    _num("robot.encoder_counts", "", None, _NONNEG,
         "encoder resolution of both joints, counts per revolution (vangogh sil quantises the measured "
         "angles to it; 0 = exact angles)", default=4096.0),
    _num("robot.noise_deg", "deg", None, _NONNEG,
         "measurement noise of the joint angles, standard deviation (vangogh sil; Gaussian, seeded)",
         default=0.01),
    _num("robot.noise_seed", "", None, _iv("[0, 4294967295]"),
         "seed of the measurement noise (vangogh sil; an integer)", default=1.0),
    _num("control.t_f", "s", "control.t_f", _POS, "derivative filter time constant of all PIDs"),
    _num("control.rate_hz", "Hz", None, _iv((f"[{RATE_MIN_HZ:g}, 1e6]",
                                              "below it a period outlasts the loops' derivative filter "
                                              "and the brush's landing; docs/CONTROLLER.md")),
         "rate of the C controller library (vangogh sil; vgc_params.rate_hz)", default=RATE_DEFAULT_HZ),
    _num("control.observer_hz", "Hz", None, _POS,
         "bandwidth of the C controller's observer in contact (vangogh sil; vgc_params.observer_hz)",
         default=OBSERVER_DEFAULT_HZ),
    _num("control.observer_approach_hz", "Hz", None, _POS,
         "bandwidth of the C controller's observer in the approach, before the first contact (vangogh sil; "
         "vgc_params.observer_approach_hz)", default=OBSERVER_APPROACH_DEFAULT_HZ),
    _flag(f"{_D}.enabled", f"{_D}.enabled", "deformation-rate PID on (thesis 5.1.4)"),
    _num(f"{_D}.rate_mm_s", "mm/s", f"{_D}.rate", _ANY, "desired deformation rate d(delta)/dt"),
    _num(f"{_D}.kp", "N s/m", f"{_D}.kp", _NONNEG, "proportional gain (force per rate error)"),
    _num(f"{_D}.ki", "N/m", f"{_D}.ki", _NONNEG, "integral gain"),
    _num(f"{_D}.kd", "N s^2/m", f"{_D}.kd", _NONNEG, "derivative gain"),
    _num(f"{_D}.umax", "N", f"{_D}.umax", _POS, "force saturation"),
    _num(f"{_D}.kaw", "m/(N s)", f"{_D}.kaw", _NONNEG, "back-calculation anti-windup gain"),
    _num(f"{_D}.land_mm_s", "mm/s", f"{_D}.land", _NONNEG,
         "landing rate: within ramp_mm of the hard point the setpoint falls linearly to it"),
    _num(f"{_D}.ramp_mm", "mm", f"{_D}.ramp", _POS, "landing distance before the hard point"),
    _flag(f"{_S}.enabled", f"{_S}.enabled", "painting-speed PID on (thesis 5.2)"),
    _num(f"{_S}.vy_cm_s", "cm/s", f"{_S}.vy", _ANY, "desired painting speed v_y"),
    _num(f"{_S}.kp", "1/s", f"{_S}.kp", _NONNEG, "proportional gain (thesis 5.2: Kp = 50)"),
    _num(f"{_S}.ki", "1/s^2", f"{_S}.ki", _NONNEG, "integral gain"),
    _num(f"{_S}.kd", "", f"{_S}.kd", _NONNEG, "derivative gain"),
    _num(f"{_S}.umax", "m/s^2", f"{_S}.umax", _POS, "saturation of the y-acceleration command"),
    _num(f"{_S}.kaw", "s", f"{_S}.kaw", _NONNEG, "back-calculation anti-windup gain"),
    _flag(f"{_Q}.enabled", f"{_Q}.enabled", "stroke-quality loop on (thesis 5.3)"),
    _num(f"{_Q}.phi_ml_cm", "mL/cm", f"{_Q}.phi", _POS, "desired stroke quality phi = Vdot / v_y"),
    _num(f"{_Q}.kp", "(cm/s)/(mL/cm)", f"{_Q}.kp", _NONNEG,
         "proportional gain (thesis 5.3: Kp = 100)"),
    _num(f"{_Q}.ki", "(cm/s)/(mL/cm s)", f"{_Q}.ki", _NONNEG, "integral gain"),
    _num(f"{_Q}.kd", "(cm/s) s/(mL/cm)", f"{_Q}.kd", _NONNEG, "derivative gain"),
    _num(f"{_Q}.umax_cm_s", "cm/s", f"{_Q}.umax", _POS, "saturation of the loop's output u_q"),
    _num(f"{_Q}.kaw", "(mL/cm)/(cm/s)", f"{_Q}.kaw", _NONNEG, "back-calculation anti-windup gain"),
    _num(f"{_Q}.def_gain", "", f"{_Q}.def_gain", _NONNEG,
         "share of u_q added to the deformation-rate setpoint"),
    _num(f"{_Q}.vy_min_cm_s", "cm/s", f"{_Q}.vy_min", _NONNEG, "lowest painting-speed setpoint"),
    _num(f"{_Q}.vy_max_cm_s", "cm/s", f"{_Q}.vy_max", _iv(f"[{_Q}.vy_min_cm_s, inf)"),
         "highest painting-speed setpoint"),
    _num(f"{_Q}.rate_min_mm_s", "mm/s", f"{_Q}.rate_min", _ANY, "lowest deformation-rate setpoint"),
    _num(f"{_Q}.rate_max_mm_s", "mm/s", f"{_Q}.rate_max", _iv(f"[{_Q}.rate_min_mm_s, inf)"),
         "highest deformation-rate setpoint"),
    # [control.approach] (thesis 6.1, 6.2; docs/MODEL.md, Approach controller)
    _flag(f"{_A}.enabled", f"{_A}.enabled",
          "task-space approach controller on: the brush tip reaches the canvas at (canvas.x, y_cm) along a "
          "minimum-jerk path at t = time_s with normal speed speed_cm_s, then the loops take over its torque"),
    _num(f"{_A}.y_cm", "cm", f"{_A}.y", _ANY,
         "the stroke's start height: the arm tip's y at first contact (the brush tip's target on the canvas)"),
    _num(f"{_A}.speed_cm_s", "cm/s", f"{_A}.speed",
         _iv(("(0, 50]", "a controlled contact is slow: the deformation-rate loop regulates tens of mm/s, and "
                         "above 50 cm/s the brush reaches its hard point within the loops' first milliseconds "
                         "(the uncontrolled S1 touches at 113 cm/s)")),
         "contact speed: the tip's normal (x) speed at first contact"),
    _num(f"{_A}.time_s", "s", f"{_A}.time",
         _iv(("(0, 60]", "a minute covers any approach of the arm's reach; with the controller on it must also "
                         "end before sim.t_max")),
         "approach time: the minimum-jerk path reaches the canvas at t = time_s"),
    _num(f"{_A}.kp", "1/s^2", f"{_A}.kp", _NONNEG, "task-space position gain of the approach controller"),
    _num(f"{_A}.kd", "1/s", f"{_A}.kd", _NONNEG, "task-space velocity gain of the approach controller"),
    # [control.angle] (arm.kind = "planar3", docs/MODEL.md 8): a PID on the brush angle
    _flag(f"{_G}.enabled", None, "brush-angle PID on (arm.kind = \"planar3\"; off, the wrist is free)",
          default=True),
    _num(f"{_G}.rate_deg_cm", "deg/cm", None, _ANY,
         "change of the brush angle setpoint per cm of stroke (0 = held at brush.angle)", default=0.0),
    _num(f"{_G}.kp", "1/s^2", None, _NONNEG, "proportional gain (angular acceleration per rad of error)",
         default=2500.0),
    _num(f"{_G}.ki", "1/s^3", None, _NONNEG, "integral gain", default=20000.0),
    _num(f"{_G}.kd", "1/s", None, _NONNEG, "derivative gain (on the measured rate)", default=100.0),
    _num(f"{_G}.umax", "rad/s^2", None, _POS, "saturation of the angular-acceleration command", default=20000.0),
    _num(f"{_G}.kaw", "s^2", None, _NONNEG, "back-calculation anti-windup gain", default=0.0004),
    *_spatial_keys("control"),
    # [sim]
    _num("sim.t_max", "s", "sim.t_max", _POS, "end time (the run ends earlier when the brush is dry)"),
    _num("sim.rtol", "", "sim.rtol",
         _iv(("[1e-13, 1e-3]", "below 1e-13 no double-precision step meets it; above 1e-3 the contact "
                               "events and the paint integral are too coarse to give a meaningful stroke")),
         "relative tolerance of the integrator",
         loose=(1e-5, "a loose tolerance: the presets use 1e-7, whose outputs agree with 1e-8's to 5e-5; "
                      "above 1e-5 the stroke's outputs and event times lose digits")),
    _num("sim.atol", "", "sim.atol",
         _iv(("(0, 1e-8]", "it is absolute, in SI state units: the paint volume is about 1e-6 m^3 and the "
                           "stroke length 0.1 m, so a larger atol leaves them uncontrolled")),
         "absolute tolerance of the integrator (state units)"),
    _num("sim.dt_out", "s", "sim.dt_out", _iv("(0, sim.t_max]"), "sample interval of the output"),
    _num("sim.h_max", "s", "sim.h_max", _NONNEG, "largest integrator step (0 = unlimited)"),
    _num("sim.event_tol", "s", "sim.event_tol",
         _iv(("(0, 1e-6]", "guard crossings are located to this time: above 1 us the contact phases and "
                           "the impacts shift by more than the integrator's own error")),
         "time tolerance of event location"),
    _num("sim.sing_eps", "", "sim.sing_eps", _iv("(0, 1)"),
         "singularity guard: the run stops when |sin q2| < sing_eps in contact"),
    _num("sim.max_samples_mb", "", "sim.max_samples_mb", _iv("(0, 1e6]"),
         "cap on the memory of the samples a run keeps (MB); the buffer grows with the run up to it"),
    _choice("sim.on_sample_cap", "sim.on_sample_cap", ("stop", "decimate"),
            "at sim.max_samples_mb: stop the run (an error), or decimate (every other grid sample "
            "dropped, sim.dt_out doubled, as often as needed)"),
)

#: Key name -> :class:`Key`.
KEY_INDEX: dict[str, Key] = {k.name: k for k in KEYS}
#: Section names (``arm``, ``brush``, ..., ``control.deformation``).
SECTIONS: tuple[str, ...] = tuple(dict.fromkeys(k.section for k in KEYS))


def _check_table() -> None:
    assert len(KEY_INDEX) == len(KEYS), "duplicate key"
    targets = [k.target for k in KEYS if k.target is not None]
    assert len(set(targets)) == len(targets), "two keys fill one field"
    known = {f"{group}.{f.name}" for group, cls in GROUPS.items() for f in fields(cls)}
    for k in KEYS:
        assert k.target is None or k.target in known, f"{k.name}: no field {k.target}"
        assert k.target is not None or k.default is not _FIELD_DEFAULT, f"{k.name}: no default"
    for group, cls in GROUPS.items():
        for f in fields(cls):
            nested = f"{group}.{f.name}" in GROUPS
            assert nested or f"{group}.{f.name}" in targets, f"no key fills {group}.{f.name}"
    for kind, names in kind_keys().items():  # every key an arm kind's layout reads is in the table
        assert all(n in KEY_INDEX for n in names), (kind, [n for n in names if n not in KEY_INDEX])
    for k in KEYS:
        assert k.unit in UNITS, f"{k.name}: unknown unit {k.unit!r}"
        for iv in k.allowed:
            for b in (iv.lo, iv.hi):
                for ref in b.references():
                    assert ref in KEY_INDEX and KEY_INDEX[ref].unit == k.unit, (k.name, ref)


_check_table()


def key(name: str) -> Key:
    """The :class:`Key` called ``name``; unknown names raise ScenarioError with a suggestion."""
    try:
        return KEY_INDEX[name]
    except KeyError:
        raise ScenarioError(f"unknown key {show(str(name))}{suggest(str(name), KEY_INDEX)}; "
                            "'vangogh presets --keys' lists the keys") from None


def key_rows() -> list[dict[str, str]]:
    """One row per key (key, unit, default, allowed, studied, doc), for listings and docs."""
    rows = []
    for k in KEYS:
        studied = ""
        if k.studied is not None:
            studied = f"{num_text(k.studied[0])}-{num_text(k.studied[1])}"
        rows.append({
            "key": k.name,
            "unit": k.unit or ("-" if k.kind == "float" else k.kind),
            "default": k.default_text(),
            "allowed": k.allowed_text(),
            "studied": studied,
            "doc": k.doc,
        })
    return rows


def keys_markdown() -> str:
    """The key table as Markdown (for the docs)."""
    cols = ("key", "unit", "default", "allowed", "studied", "doc")
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in key_rows():
        lines.append("| " + " | ".join(f"`{r['key']}`" if c == "key" else r[c].replace("|", "\\|")
                                       for c in cols) + " |")
    return "\n".join(lines) + "\n"


__all__ = ["GROUPS", "KEYS", "KEY_INDEX", "Key", "SECTIONS", "UNSET", "is_unset", "key", "key_rows", "keys_markdown"]
