"""The layout of a painting model: one declaration of its states, parameters, observables, modes and
terminals, from which everything else is derived.

``painting.py`` builds its SymPy symbols from it, ``scenario`` packs the parameter vector P and the
initial state as list comprehensions over it (each entry names the scenario key that sets it), the
series dtype and the CSV headers with their units, ``kernels.json``, the C system table and the tables of
``generated/LAYOUT.md`` come from it. No code outside this module indexes P, the state or the
observables by number.

A painting model is a link model and an arm kind (``naming.ARM_KINDS``, scenario key ``arm.kind``). The
arm's part is derived from the kind's number of links (``q1..qn``, ``dq1..dqn``; ``L1..Ln, m1..mn,
I1..In, g0``); the world's part is shared by every kind (``WORLD_STATES``, ``WORLD_PARAMETERS``,
``OBSERVABLES``), and a kind may append its own entries (``KIND_LAYOUTS``: the third joint's torque and
limit, the brush angle and its loop ...) after them, so the thesis's model (``planar2``) keeps its
layout and every kind's P and state are packed the same way.
SymPy-free and NumPy-free: every layer may import it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from types import MappingProxyType
from typing import Any

from . import naming


@dataclass(frozen=True)
class Quantity:
    """A named entry of a vector: a state, a parameter or an observable."""

    name: str
    unit: str  # SI, as printed in docs ("m^3", "rad/s", "N s/m"); "" for dimensionless
    doc: str

    @property
    def csv_suffix(self) -> str:
        """The unit as a column-name suffix: ``rad/s`` -> ``rad_s``, ``m^3`` -> ``m3``."""
        return self.unit.replace("^", "").replace("/", "_").replace(" ", "_")


@dataclass(frozen=True)
class State(Quantity):
    """An entry of the state; ``initial`` is the scenario key of its initial value ("" starts at 0)."""

    initial: str = ""


@dataclass(frozen=True)
class Parameter(Quantity):
    """An entry of P; ``key`` is the scenario key that sets it (docs: ``vangogh presets --keys``), or ""
    for a constant of the model that users do not set, whose value is then ``default`` (SI)."""

    key: str = ""
    default: float = 0.0
    choices: tuple[str, ...] = ()
    """For a key of kind "choice": its choices; the entry is the chosen one's index (0, 1, ...)."""
    component: int = -1
    """For a key whose SI value is a vector (a stroke's path): the entry's index in it."""

    def pack(self, values_si: Mapping[str, Any]) -> float:
        """This entry's SI value from a scenario's SI values (flags as 0/1, choices as indices)."""
        if not self.key:
            return self.default
        v = values_si[self.key]
        if self.component >= 0:
            return float(v[self.component])
        return float(self.choices.index(v)) if self.choices else float(v)


@dataclass(frozen=True)
class ModeSpec:
    """A mode of the automaton: which parts of the contact model are on in it."""

    name: str
    contact: bool  # the brush touches the canvas: spring, friction, paint, speed and quality loops
    snubber: bool  # snubber spring and damper engaged
    hard: bool  # holonomic constraint x = x_hard
    doc: str = ""


@dataclass(frozen=True)
class Terminal:
    """An outcome that ends the run: a guard's target (its code is < 0, as in vg_hybrid.h)."""

    name: str
    code: int
    doc: str = ""

def arm_states(links: naming.Arm) -> tuple[State, ...]:
    """The arm's states: ``q1..qn`` then ``dq1..dqn``, starting at ``robot.q<i>``, ``robot.dq<i>``
    (the spatial arm's: ``spatial_arm_states``)."""
    if links == naming.SPATIAL:
        return spatial_arm_states()
    return (*(State(f"q{i}", "rad", f"angle of joint {i}", f"robot.q{i}") for i in range(1, links + 1)),
            *(State(f"dq{i}", "rad/s", f"rate of joint {i}", f"robot.dq{i}") for i in range(1, links + 1)))


#: the painting model's states after the arm's (q1..qn, dq1..dqn)
WORLD_STATES: tuple[State, ...] = (
    State("V", "m^3", "paint volume on the brush", "brush.capacity"),
    State("I_def", "m", "integral of the deformation-rate error"),
    State("I_spd", "m", "integral of the painting-speed error"),
    State("I_q", "m^2/s", "integral of the quality error (m^3/m s)"),
    State("f_def", "m/s", "derivative filter state, deformation-rate PID (in the approach mode with "
          "control.approach on: the approach clock t_a, s)"),
    State("f_spd", "m/s", "derivative filter state, painting-speed PID"),
    State("f_q", "m^3/m", "derivative filter state, quality PID"),
    State("W_tau", "J", "work of all joint torques (input + control)"),
    State("E_damp", "J", "energy dissipated by joint damping"),
    State("E_snub", "J", "energy dissipated by the snubber damper"),
    State("E_fric", "J", "energy dissipated by friction"),
    State("E_impact", "J", "kinetic energy lost in impacts (jumps at resets)"),
    State("s_len", "m", "stroke length, integral of abs(v_y) over the contact modes"),
    State("area", "m^2", "paint area, integral of s_w abs(v_y) over the contact modes"),
)


def arm_parameters(links: naming.Arm) -> tuple[Parameter, ...]:
    """The arm's parameters ``p = (L1..Ln, m1..mn, I1..In, g0)`` (docs/MODEL.md section 1; the spatial
    arm's: ``spatial_arm_parameters``)."""
    if links == naming.SPATIAL:
        return spatial_arm_parameters()
    r = range(1, links + 1)
    return (
        *(Parameter(f"L{i}", "m", f"length of link {i}", f"arm.L{i}") for i in r),
        *(Parameter(f"m{i}", "kg", f"mass of link {i}", f"arm.m{i}") for i in r),
        *(Parameter(f"I{i}", "kg m^2", f"inertia of link {i} about its centre of mass", f"arm.I{i}") for i in r),
        Parameter("g0", "m/s^2", "gravity, along -y", "arm.g0"),
    )


def spatial_arm_states() -> tuple[State, ...]:
    """The spatial arm's states: ``q0`` (the base, about the vertical), ``q1``, ``q2`` (the planar joints),
    then their rates, starting at ``robot.q<i>``, ``robot.dq<i>``."""
    return (*(State(f"q{i}", "rad", f"angle of joint {i}", f"robot.q{i}") for i in range(3)),
            *(State(f"dq{i}", "rad/s", f"rate of joint {i}", f"robot.dq{i}") for i in range(3)))


def spatial_arm_parameters() -> tuple[Parameter, ...]:
    """The spatial arm's parameters ``p = (L1, L2, m1, m2, I1, I2, Ix1, Ix2, Iy1, Iy2, I0, g0)``: the
    2-link arm's, then each link's two other principal inertias and the base's (docs/MODEL.md, the
    spatial arm); with the base held they reduce to the 2-link arm's."""
    planar = arm_parameters(2)
    r = (1, 2)
    return (
        *planar[:-1],
        *(Parameter(f"Ix{i}", "kg m^2", f"inertia of link {i} about its own axis (centre of mass)", f"arm.Ix{i}")
          for i in r),
        *(Parameter(f"Iy{i}", "kg m^2", f"inertia of link {i} about its third principal axis, in the arm's plane "
                    "(centre of mass)", f"arm.Iy{i}") for i in r),
        Parameter("I0", "kg m^2", "inertia of the base (turntable) about the vertical axis", "arm.I0"),
        planar[-1],
    )


def joint_torque(i: int) -> Parameter:
    """The constant torque of joint ``i`` (``robot.tau<i>``)."""
    return Parameter(f"tau{i}", "N m", f"constant torque on joint {i}", f"robot.tau{i}")


def joint_torque_limit(i: int) -> Parameter:
    """The torque limit of joint ``i`` (``robot.tau_max<i>``)."""
    return Parameter(f"tau_max{i}", "N m", f"torque limit of joint {i} (|tau{i}| <= tau_max{i}, input + control)",
                     f"robot.tau_max{i}")


def joint_torque_observable(i: int) -> Quantity:
    return Quantity(f"tau{i}", "N m", f"torque on joint {i} (input + control)")


_D, _S, _Q, _A = "control.deformation", "control.speed", "control.quality", "control.approach"

#: the hard point's kinds (``brush.hard_point``), in the order of their P value 0, 1
HARD_POINT_KINDS: tuple[str, ...] = ("one_sided", "held")
#: the readings of g in the stroke width (3.29) (``brush.width_reading``), in the order of P's g_hard 0, 1
WIDTH_READINGS: tuple[str, ...] = ("length", "hard_point")

#: the painting model's parameters after the arm's, in P order (SI; the key's unit is the thesis's)
WORLD_PARAMETERS: tuple[Parameter, ...] = (
    Parameter("L_b", "m", "brush length", "brush.length"),
    Parameter("b_w", "m", "brush width", "brush.width"),
    Parameter("V_max", "m^3", "brush capacity (initial paint volume)", "brush.capacity"),
    Parameter("k1", "N/m", "brush spring constant", "brush.k1"),
    Parameter("k2", "N/m", "snubber spring constant", "brush.k2"),
    Parameter("b2", "N s/m", "snubber damper constant", "brush.b2"),
    Parameter("a", "m", "deformation at which the snubber engages", "brush.a"),
    Parameter("h", "m", "hard part of the brush (hard point at L_b - h)", "brush.h"),
    Parameter("x_c", "m", "canvas plane x = x_c", "canvas.x"),
    Parameter("alpha", "N s/m", "wet-brush viscous friction coefficient", "canvas.alpha"),
    Parameter("mu", "N s/m", "dry-brush viscous friction coefficient", "canvas.mu"),
    Parameter("eta", "m^2/s", "absorption coefficient", "canvas.eta"),
    Parameter("z_min", "", "stroke width / brush width without deformation", "brush.z_min"),
    Parameter("z_max", "", "stroke width / brush width at full deformation", "brush.z_max"),
    Parameter("beta_min", "", "deposition factor of a dry brush", "brush.beta_min"),
    Parameter("beta_max", "", "deposition factor of a wet brush", "brush.beta_max"),
    joint_torque(1),
    joint_torque(2),
    Parameter("d", "N m s/rad", "joint viscous damping, both joints", "robot.damping"),
    Parameter("sing_eps", "", "singularity guard threshold on abs(sin q2)", "sim.sing_eps"),
    Parameter("def_on", "", "deformation-rate PID on (0/1)", f"{_D}.enabled"),
    Parameter("def_rate", "m/s", "desired deformation rate d(delta)/dt", f"{_D}.rate_mm_s"),
    Parameter("def_kp", "N s/m", "deformation-rate PID, proportional gain", f"{_D}.kp"),
    Parameter("def_ki", "N/m", "deformation-rate PID, integral gain", f"{_D}.ki"),
    Parameter("def_kd", "N s^2/m", "deformation-rate PID, derivative gain", f"{_D}.kd"),
    Parameter("def_umax", "N", "deformation-rate PID, force saturation", f"{_D}.umax"),
    Parameter("def_kaw", "m/(N s)", "deformation-rate PID, back-calculation gain", f"{_D}.kaw"),
    Parameter("spd_on", "", "painting-speed PID on (0/1)", f"{_S}.enabled"),
    Parameter("spd_vy", "m/s", "desired painting speed v_y", f"{_S}.vy_cm_s"),
    Parameter("spd_kp", "1/s", "painting-speed PID, proportional gain", f"{_S}.kp"),
    Parameter("spd_ki", "1/s^2", "painting-speed PID, integral gain", f"{_S}.ki"),
    Parameter("spd_kd", "", "painting-speed PID, derivative gain", f"{_S}.kd"),
    Parameter("spd_umax", "m/s^2", "painting-speed PID, acceleration saturation", f"{_S}.umax"),
    Parameter("spd_kaw", "s", "painting-speed PID, back-calculation gain", f"{_S}.kaw"),
    Parameter("q_on", "", "quality loop on (0/1)", f"{_Q}.enabled"),
    Parameter("q_phi", "m^3/m", "desired quality phi", f"{_Q}.phi_ml_cm"),
    Parameter("q_kp", "(m/s)/(m^3/m)", "quality PID, proportional gain", f"{_Q}.kp"),
    Parameter("q_ki", "(m/s)/(m^3/m s)", "quality PID, integral gain", f"{_Q}.ki"),
    Parameter("q_kd", "(m/s) s/(m^3/m)", "quality PID, derivative gain", f"{_Q}.kd"),
    Parameter("q_umax", "m/s", "saturation of the quality loop's output u_q", f"{_Q}.umax_cm_s"),
    Parameter("q_kaw", "(m^3/m)/(m/s)", "quality PID, back-calculation gain", f"{_Q}.kaw"),
    Parameter("q_def_gain", "", "share of u_q added to the deformation-rate setpoint", f"{_Q}.def_gain"),
    Parameter("vy_min", "m/s", "lowest painting-speed setpoint", f"{_Q}.vy_min_cm_s"),
    Parameter("vy_max", "m/s", "highest painting-speed setpoint", f"{_Q}.vy_max_cm_s"),
    Parameter("def_rate_min", "m/s", "lowest deformation-rate setpoint", f"{_Q}.rate_min_mm_s"),
    Parameter("def_rate_max", "m/s", "highest deformation-rate setpoint", f"{_Q}.rate_max_mm_s"),
    Parameter("t_f", "s", "derivative filter time constant of all PIDs", "control.t_f"),
    Parameter("def_land", "m/s", "landing deformation rate on the hard point", f"{_D}.land_mm_s"),
    Parameter("def_ramp", "m", "landing distance before the hard point", f"{_D}.ramp_mm"),
    Parameter("hard_held", "", "hard point kind: 0 one-sided (left when lambda < 0), 1 held once reached",
              "brush.hard_point", choices=HARD_POINT_KINDS),
    joint_torque_limit(1),
    joint_torque_limit(2),
    Parameter("g_hard", "", "stroke-width reading: 0 g = delta / L_b (3.29), 1 g = delta / (L_b - h) (5.1.4)",
              "brush.width_reading", choices=WIDTH_READINGS),
)

def approach_parameters(joints: range, target_height: bool) -> tuple[Parameter, ...]:
    """The task-space approach controller's parameters (docs/MODEL.md, Approach controller) of an arm with
    ``joints``, after the rest of P: its switch, target and gains, then its start, the scenario's start
    configuration (``robot.q<i>``, ``robot.dq<i>`` read a second time, as constants). ``target_height``:
    the target's height is its own key (the 2-link arm's ``y_cm``); else the model's (the two-axis
    model's: the path's start)."""
    return (
        Parameter("ap_on", "", "task-space approach controller on (0/1)", f"{_A}.enabled"),
        *((Parameter("ap_y", "m", "approach target: the arm tip's (stroke's start) height y at first contact",
                     f"{_A}.y_cm"),) if target_height else ()),
        Parameter("ap_v", "m/s", "approach target: the tip's normal (x) speed at first contact", f"{_A}.speed_cm_s"),
        Parameter("ap_T", "s", "approach time: first contact at t = ap_T", f"{_A}.time_s"),
        Parameter("ap_kp", "1/s^2", "approach controller, task-space position gain", f"{_A}.kp"),
        Parameter("ap_kd", "1/s", "approach controller, task-space velocity gain", f"{_A}.kd"),
        *(Parameter(f"ap_q{i}", "rad", f"approach path's start: joint {i} angle (the initial robot.q{i})",
                    f"robot.q{i}") for i in joints),
        *(Parameter(f"ap_dq{i}", "rad/s", f"approach path's start: joint {i} rate (the initial robot.dq{i})",
                    f"robot.dq{i}") for i in joints),
    )


#: the 2-link arm's approach controller (``KIND_LAYOUTS["planar2"]``): its target height a key of its own
APPROACH_PARAMETERS: tuple[Parameter, ...] = approach_parameters(range(1, 3), target_height=True)

#: THE on/off parameters of the model's feedback loops (the deformation-rate, painting-speed and quality
#: PIDs, the approach controller): switched off together where something else drives the joints (the C
#: controller in the loop, an optimal plan)
LOOP_SWITCHES: tuple[str, ...] = ("def_on", "spd_on", "q_on", "ap_on")

#: recorded with every sample, after the state
OBSERVABLES: tuple[Quantity, ...] = (
    Quantity("x", "m", "brush-holder (arm tip) x"),
    Quantity("y", "m", "arm tip y"),
    Quantity("dx", "m/s", "tip x velocity (= deformation rate)"),
    Quantity("dy", "m/s", "tip y velocity v_y (painting speed)"),
    Quantity("deformation", "m", "brush deformation delta = x + L_b - x_c"),
    Quantity("F_spring", "N", "brush spring force k1 delta"),
    Quantity("F_snubber", "N", "snubber force k2 (delta - a) + b2 dx"),
    Quantity("F_brush", "N", "F_spring + F_snubber"),
    Quantity("F_friction", "N", "friction force magnitude sigma abs(v_y)"),
    Quantity("lambda_", "N", "Lagrange multiplier of the hard point (3.17)"),
    Quantity("F_tip_x", "N", "tip force (3.19), x"),
    Quantity("F_tip_y", "N", "tip force (3.19), y"),
    Quantity("Vdot", "m^3/s", "paint deposition rate s_w eta beta"),
    Quantity("sigma", "N s/m", "viscous friction coefficient"),
    Quantity("beta", "", "deposition factor"),
    Quantity("z", "", "stroke width / brush width"),
    Quantity("stroke_width", "m", "stroke width s_w = b_w z"),
    Quantity("phi", "m^3/m", "stroke quality Vdot / v_y"),
    joint_torque_observable(1),
    joint_torque_observable(2),
    Quantity("rate_d", "m/s", "deformation-rate setpoint"),
    Quantity("vy_d", "m/s", "painting-speed setpoint"),
    Quantity("E_kin", "J", "kinetic energy"),
    Quantity("E_pot", "J", "potential energy (gravity)"),
    Quantity("E_spring", "J", "energy stored in the brush spring and snubber"),
)

#: the modes, in index order (index 0 is where a run starts)
MODES: tuple[ModeSpec, ...] = (
    ModeSpec("approach", False, False, False, "free arm"),
    ModeSpec("spring", True, False, False, "+ brush spring, friction, paint"),
    ModeSpec("snubber", True, True, False, "+ snubber"),
    ModeSpec("hard", True, True, True, "+ holonomic constraint x = x_hard (lambda)"),
)

#: the outcomes that end a run (besides t_max, which is a status)
TERMINALS: tuple[Terminal, ...] = (
    Terminal("dry", -1, "the paint volume reached 0"),
    Terminal("singular", -2, "abs(sin q2) < sing_eps: the arm reached a singular configuration"),
    Terminal("collision", -3, "a joint reached the canvas plane (x >= x_c): the arm would pass through it"),
)


@dataclass(frozen=True)
class KindLayout:
    """What an arm kind appends to the shared layout, after the world's entries (in this order)."""

    states: tuple[State, ...] = ()
    parameters: tuple[Parameter, ...] = ()
    observables: tuple[Quantity, ...] = ()


def extra_joints(first: int, links: int) -> KindLayout:
    """The joints ``first..links`` beyond the two of the shared layout: their torques, limits and
    observed torques (their angles and rates are the arm's states, their links the arm's parameters)."""
    r = range(first, links + 1)
    return KindLayout(parameters=(*(joint_torque(i) for i in r), *(joint_torque_limit(i) for i in r)),
                      observables=tuple(joint_torque_observable(i) for i in r))


_G = "control.angle"
#: the brush-angle range (rad): the axial deformation L_b - (x_c - x_H) / cos(theta) needs |theta| < 90
#: deg, and past 60 deg the hairs lie along the canvas (docs/MODEL.md, the tilted brush)
BRUSH_ANGLE_MAX_DEG = 60.0

#: the tilted brush on a third joint (``planar3``, docs/MODEL.md 8): joint 3's entries, then the brush
#: angle's setpoint and its loop (a PID on theta, the last link's absolute angle, through M J^-1 e_theta)
TILTED = KindLayout(
    states=(State("I_ang", "rad s", "integral of the brush-angle error"),),
    parameters=(
        *extra_joints(3, 3).parameters,
        Parameter("theta_b", "rad", "brush angle setpoint: the brush axis to the canvas normal (+x), "
                  "counter-clockwise", "brush.angle"),
        Parameter("theta_rate", "rad/m", "change of the brush angle setpoint per metre of stroke", f"{_G}.rate_deg_cm"),
        Parameter("ang_on", "", "brush-angle PID on (0/1)", f"{_G}.enabled"),
        Parameter("ang_kp", "1/s^2", "brush-angle PID, proportional gain", f"{_G}.kp"),
        Parameter("ang_ki", "1/s^3", "brush-angle PID, integral gain", f"{_G}.ki"),
        Parameter("ang_kd", "1/s", "brush-angle PID, derivative gain (on the measured rate)", f"{_G}.kd"),
        Parameter("ang_umax", "rad/s^2", "brush-angle PID, angular-acceleration saturation", f"{_G}.umax"),
        Parameter("ang_kaw", "s^2", "brush-angle PID, back-calculation gain", f"{_G}.kaw"),
    ),
    observables=(
        *extra_joints(3, 3).observables,
        Quantity("theta", "rad", "brush angle: the last link's absolute angle q1 + q2 + q3"),
        Quantity("theta_d", "rad", "brush angle setpoint (theta_b + theta_rate s_len)"),
        Quantity("y_contact", "m", "y of the contact point, where the brush axis meets the canvas"),
    ),
)


#: the number of cubic Bezier segments of a two-axis stroke's path (``spatial3``; a constant of the model:
#: P holds 3N + 1 control points per coordinate, segment k over u in [k, k + 1] with points 3k .. 3k + 3)
PATH_SEGMENTS = 8
#: the control points of the path, per coordinate
PATH_POINTS = 3 * PATH_SEGMENTS + 1
#: the scenario key of the path (its SI value: y of every control point, then z of every control point)
PATH_KEY = "stroke.path"
_P = "control.path"


def two_axis_layout() -> KindLayout:
    """The two-axis model's entries (``spatial3``, docs/MODEL.md 6): the base joint's torque and limit, the
    path parameter ``u``, the path follower's gains and the path; the third axis and the path observed."""
    base = extra_joints(0, 0)
    return KindLayout(
        states=(State("u", "", "path parameter: segment index + the segment's own parameter (0 at the start)"),),
        parameters=(
            *base.parameters,
            Parameter("path_on", "", "path follower on (0/1): in-plane computed torque, cross-track and along-track "
                      "loops, gravity and Coriolis compensation", f"{_P}.enabled"),
            Parameter("path_kp", "1/s^2", "path follower, cross-track (and approach hold) proportional gain", f"{_P}.kp"),
            Parameter("path_kd", "1/s", "path follower, cross-track (and approach hold) derivative gain", f"{_P}.kd"),
            Parameter("path_ku", "1/s", "path parameter's pull towards the tip's closest point of the path", f"{_P}.ku"),
            *(Parameter(f"path_y{i}", "m", f"path control point {i}, height y", PATH_KEY, component=i)
              for i in range(PATH_POINTS)),
            *(Parameter(f"path_z{i}", "m", f"path control point {i}, position z along the canvas", PATH_KEY,
                        component=PATH_POINTS + i) for i in range(PATH_POINTS)),
            # the approach controller, to the path's start (docs/MODEL.md 6, the approach)
            *approach_parameters(range(3), target_height=False),
        ),
        observables=(
            *base.observables,
            Quantity("z_tip", "m", "arm tip z, along the canvas (z is the width ratio of (3.28))"),
            Quantity("dz_tip", "m/s", "tip z velocity"),
            Quantity("speed", "m/s", "painting speed: the tip's speed in the canvas plane sqrt(dy^2 + dz_tip^2)"),
            Quantity("F_tip_z", "N", "tip force (3.19), z"),
            Quantity("path_y", "m", "the path's reference point p(u), y"),
            Quantity("path_z", "m", "the path's reference point p(u), z"),
            Quantity("e_t", "m", "along-track error (tip - p(u)) . t, t the path's unit tangent"),
            Quantity("e_n", "m", "cross-track error (tip - p(u)) . n, n the path's normal in the canvas plane"),
            Quantity("kappa", "1/m", "the path's signed curvature at u"),
        ),
    )


#: THE per-kind entries after the shared ones (``planar2``: the thesis's layout and its approach controller)
KIND_LAYOUTS: dict[str, KindLayout] = {
    "planar2": KindLayout(parameters=APPROACH_PARAMETERS),
    "planar3": TILTED,
    "spatial3": two_axis_layout(),
}


@dataclass(frozen=True)
class PaintingLayout:
    """The layout of one painting model (one link model, one arm kind)."""

    model: str
    kind: str
    states: tuple[State, ...]
    parameters: tuple[Parameter, ...]
    observables: tuple[Quantity, ...]
    modes: tuple[ModeSpec, ...]
    terminals: tuple[Terminal, ...]

    @property
    def links(self) -> int:
        """The arm's number of joints (the kind's)."""
        return naming.ARM_KINDS[self.kind].links

    # -- names and indices ------------------------------------------------------------------------
    @property
    def state_names(self) -> tuple[str, ...]:
        return tuple(q.name for q in self.states)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(q.name for q in self.parameters)

    @property
    def observable_names(self) -> tuple[str, ...]:
        return tuple(q.name for q in self.observables)

    @property
    def mode_names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.modes)

    @property
    def n_arm_parameters(self) -> int:
        return len(arm_parameters(naming.kind_arm(self.kind)))

    @property
    def arm_parameters(self) -> tuple[Parameter, ...]:
        return self.parameters[: self.n_arm_parameters]

    @property
    def world_parameters(self) -> tuple[Parameter, ...]:
        return self.parameters[self.n_arm_parameters :]

    @property
    def world_states(self) -> tuple[State, ...]:
        return self.states[2 * self.links :]

    def state(self, name: str) -> int:
        return _index(self.state_names, name, "state")

    def parameter(self, name: str) -> int:
        return _index(self.parameter_names, name, "parameter")

    def observable(self, name: str) -> int:
        return _index(self.observable_names, name, "observable")

    def mode(self, name: str) -> int:
        return _index(self.mode_names, name, "mode")

    # -- packing from a scenario's SI values (key -> value) ---------------------------------------------
    def pack_parameters(self, values_si: Mapping[str, Any]) -> list[float]:
        """P from a scenario's SI values: each entry read by its key (flags as 0/1), or its default."""
        return [p.pack(values_si) for p in self.parameters]

    def pack_initial_state(self, values_si: Mapping[str, Any]) -> list[float]:
        """y0 from a scenario's SI values: each state from its ``initial`` key, or 0."""
        return [float(values_si[q.initial]) if q.initial else 0.0 for q in self.states]

    def terminal(self, name: str) -> Terminal:
        for t in self.terminals:
            if t.name == name:
                return t
        raise KeyError(f"{name!r} is not a terminal of the {self.model} painting model")

    @property
    def contact_modes(self) -> tuple[int, ...]:
        """Indices of the modes in which the brush touches the canvas."""
        return tuple(i for i, m in enumerate(self.modes) if m.contact)

    @property
    def loop_switch_keys(self) -> tuple[str, ...]:
        """The scenario keys of the :data:`LOOP_SWITCHES` this layout has (P order)."""
        return tuple(p.key for p in self.parameters if p.name in LOOP_SWITCHES)

    # -- the sample layout: t, phase (the mode index), the states, the observables -------------------
    @property
    def series_columns(self) -> tuple[tuple[str, str | None], ...]:
        """(field, CSV unit suffix; None for ``phase``), in the compiled run's row layout."""
        return (("t", "s"), ("phase", None),
                *((q.name, q.csv_suffix) for q in (*self.states, *self.observables)))

    # -- generated names ----------------------------------------------------------------------------
    @property
    def unit(self) -> str:
        return naming.painting_unit(self.model, self.kind)

    @property
    def system(self) -> str:
        return naming.painting_system(self.model, self.kind)

    def kernel(self, what: str, mode: str | None = None) -> str:
        return naming.painting_kernel(self.model, self.kind, what, mode)


def _index(names: tuple[str, ...], name: str, what: str) -> int:
    try:
        return names.index(name)
    except ValueError:
        raise KeyError(f"{name!r} is not a {what} (one of {', '.join(names)})") from None


@cache
def painting_layout(model: str = "centre_of_mass", kind: str = naming.DEFAULT_KIND) -> PaintingLayout:
    """The layout of the painting model of arm kind ``kind`` (``naming.ARM_KINDS``) and link model ``model``."""
    naming.check_model(model)
    arm = naming.kind_arm(kind)
    extra = KIND_LAYOUTS[kind]
    return PaintingLayout(
        model=model,
        kind=kind,
        states=(*arm_states(arm), *WORLD_STATES, *extra.states),
        parameters=(*arm_parameters(arm), *WORLD_PARAMETERS, *extra.parameters),
        observables=(*OBSERVABLES, *extra.observables),
        modes=MODES,
        terminals=TERMINALS,
    )


def link_lengths(kind: str) -> tuple[str, ...]:
    """The scenario keys of an arm kind's link lengths (``arm.L1`` ...), from its layout."""
    return tuple(p.key for p in painting_layout(naming.MODELS[0], kind).arm_parameters if p.name.startswith("L"))


@cache
def kind_keys() -> Mapping[str, tuple[str, ...]]:
    """Arm kind -> the scenario keys its layout reads (parameters and initial states), in layout order
    (computed once: every scenario's validation reads it)."""
    out = {}
    for kind in naming.ARM_KINDS:
        L = painting_layout(naming.MODELS[0], kind)
        out[kind] = tuple(dict.fromkeys([*(p.key for p in L.parameters if p.key),
                                         *(q.initial for q in L.states if q.initial)]))
    return MappingProxyType(out)
