"""The standalone C controller library (``generated/controller/<arm>/vgc.{h,c}``): the one declaration of
its parameters, its state and its status codes.

The library runs the painting model's own loops (the deformation-rate PID, the painting-speed PID and
the stroke-quality loop of ``symbolic/painting.py``) on a robot, at a fixed rate, from measured joint
angles only: an observer runs the painting model's flow (arm, brush, friction, paint) on its estimate,
corrected by the measured angles, and the loops act on that estimate (docs/CONTROLLER.md).

Its C structs are generated from this module: ``vgc_params`` holds every parameter of the painting
layout (by name, in P order) and then :data:`CONTROLLER_PARAMETERS`; ``vgc_state`` holds
:data:`STATE_FIELDS`; ``vgc_abi()`` lists every field's offset and size and :data:`STATUS` (the ctypes
mirror of ``runtime/controller.py`` is built from the same tables and checked against it at load).
SymPy-free and NumPy-free.
"""

from __future__ import annotations

from dataclasses import dataclass

from .layout import PaintingLayout, Parameter

#: the lowest controller rate vgc_init accepts (Hz): below it the period (10 ms) is the derivative
#: filter's time constant (control.t_f) and the observer's angle prediction spans more than the
#: brush's landing (control.deformation.ramp_mm at its rate); the loops' own bound is checked at the
#: first contact (LOOP_RATIO_MAX)
RATE_MIN_HZ = 100.0
#: the bound of the sampled deformation-rate loop, checked by vgc_step when the estimate first touches
#: the canvas: its proportional gain acts on the tip's x velocity through the arm's task-space mass m_x
#: (1 / (J M^-1 J^T)_xx at the measured angles); held over a period h (zero-order hold) the loop's pole
#: is 1 - kp h / m_x, stable only while kp h / m_x < 2 (kp the discretised gain, def_kp + def_ki h).
#: Above it vgc_step returns VGC_ERR_RATE (docs/CONTROLLER.md)
LOOP_RATIO_MAX = 2.0
#: the default rate (Hz) and observer bandwidths (Hz): in contact, and in the approach (the free arm,
#: whose model is the best known: a lower bandwidth filters the encoder's quantisation out of the rates
#: the approach controller acts on; docs/CONTROLLER.md, The observer's bandwidth)
RATE_DEFAULT_HZ = 1000.0
OBSERVER_DEFAULT_HZ = 3.0
OBSERVER_APPROACH_DEFAULT_HZ = 1.0


#: the controller's own parameters, after the painting layout's in ``vgc_params`` (SI; the key's unit
#: is the scenario's)
CONTROLLER_PARAMETERS: tuple[Parameter, ...] = (
    Parameter("rate_hz", "Hz", "controller rate: vgc_step is called every 1 / rate_hz seconds",
              "control.rate_hz", RATE_DEFAULT_HZ),
    Parameter("observer_hz", "Hz", "observer bandwidth: both poles of its angle-error dynamics at "
              "exp(-2 pi observer_hz / rate_hz), in contact", "control.observer_hz", OBSERVER_DEFAULT_HZ),
    Parameter("observer_approach_hz", "Hz", "observer bandwidth in the approach (the modes without contact)",
              "control.observer_approach_hz", OBSERVER_APPROACH_DEFAULT_HZ),
)

#: the observer's gain sets in ``vgc_state.gain_q``/``gain_dq``, indexed by the mode's contact flag
#: (0: the approach, 1: in contact), with the bandwidth each is computed from
OBSERVER_GAINS: tuple[str, ...] = ("observer_approach_hz", "observer_hz")


@dataclass(frozen=True)
class Field:
    """A field of ``vgc_state``: a C scalar or array; ``length`` a number or a size's name."""

    name: str
    ctype: str  # "double", "int" or "long"
    length: str | int
    doc: str


#: the sizes a field's length may name, from a layout (and VGC_MAX_GUARDS)
def sizes(layout: PaintingLayout) -> dict[str, int]:
    return {"ny": len(layout.states), "n_obs": len(layout.observables), "n_p": len(layout.parameters),
            "links": layout.links, "n_scratch": len(layout.states) + MAX_GUARDS}


#: guards per mode the library's scratch space holds (the painting modes have at most 5)
MAX_GUARDS = 16

#: THE fields of ``vgc_state``, in order (the caller allocates it: ``sizeof(vgc_state)``, no allocation
#: inside the library)
STATE_FIELDS: tuple[Field, ...] = (
    Field("y", "double", "ny", "the estimated state of the painting model (its layout's order)"),
    Field("obs", "double", "n_obs", "the observables at the estimate (its layout's order; tau1, tau2 = the output)"),
    Field("P", "double", "n_p", "the parameters as the kernels read them: the loops' gains discretised"),
    Field("scratch", "double", "n_scratch", "the flow and guards at the estimate (scratch)"),
    Field("y_next", "double", "ny", "a reset's or a projection's result (scratch)"),
    Field("tau", "double", "links", "the torques written by the last step (N m)"),
    Field("innovation", "double", "links", "measured minus predicted angles at the last step (rad)"),
    Field("h", "double", 1, "the period 1 / rate_hz (s)"),
    Field("gain_q", "double", len(OBSERVER_GAINS), "observer gain on the angles (alpha): [approach, contact]"),
    Field("gain_dq", "double", len(OBSERVER_GAINS), "observer gain on the rates (beta / h, 1/s): [approach, contact]"),
    Field("t", "double", 1, "the time of the last step (s)"),
    Field("loop_ratio", "double", 1, "def_kp h / m_x at the first contact (the sampled loop needs < 2; 0 before)"),
    Field("mode", "int", 1, "the estimated mode (the layout's index), or a terminal's code (< 0)"),
    Field("status", "int", 1, "the last step's return value"),
    Field("ready", "int", 1, "1 after a successful vgc_init"),
    Field("started", "int", 1, "0 until the first step"),
    Field("bad_param", "int", 1, "vgc_init's rejected parameter (its index in vgc_params), or -1"),
    Field("steps", "long", 1, "steps taken"),
    Field("transitions", "long", 1, "mode transitions of the estimate"),
)


@dataclass(frozen=True)
class Status:
    name: str
    code: int
    doc: str


#: THE return values of vgc_init and vgc_step besides the terminals (< 0, the layout's: the estimate
#: reached dry, singular or collision; the loops are then off and the constant torques are written)
STATUS: tuple[Status, ...] = (
    Status("VGC_OK", 0, "a step was taken"),
    Status("VGC_ERR_PARAMS", 10, "vgc_init: a parameter is non-finite or out of its range (vgc_state.bad_param)"),
    Status("VGC_ERR_RATE", 11, "vgc_init: rate_hz below VGC_RATE_MIN_HZ; vgc_step: at the first contact the "
           "sampled deformation-rate loop would be unstable, def_kp h / m_x >= VGC_LOOP_RATIO_MAX "
           "(vgc_state.loop_ratio; the constant torques are written)"),
    Status("VGC_ERR_INPUT", 12, "vgc_step: a measured angle or the time is not finite (nothing changed; "
           "the last torques are written again)"),
    Status("VGC_ERR_TIME", 13, "vgc_step: t is not the last step's t + 1 / rate_hz (within half a period; "
           "nothing changed; the last torques are written again)"),
    Status("VGC_ERR_STATE", 14, "vgc_step: the estimate became non-finite (the last torques are written "
           "again; call vgc_init)"),
    Status("VGC_ERR_NOT_INIT", 15, "vgc_step before a successful vgc_init"),
)


@dataclass(frozen=True)
class ParamCheck:
    """A range a ``vgc_params`` field must be in (checked by vgc_init; the scenario's keys check the
    same ranges before)."""

    name: str
    lo: float
    hi: float
    lo_open: bool
    doc: str


_INF = float("inf")

#: the parameters vgc_init checks beyond being finite
PARAM_CHECKS: tuple[ParamCheck, ...] = (
    ParamCheck("rate_hz", RATE_MIN_HZ, 1e6, False, "the controller rate"),
    ParamCheck("observer_hz", 0.0, _INF, True, "the observer bandwidth in contact"),
    ParamCheck("observer_approach_hz", 0.0, _INF, True, "the observer bandwidth in the approach"),
    ParamCheck("t_f", 0.0, _INF, True, "the derivative filter time constant"),
    ParamCheck("tau_max1", 0.0, _INF, True, "the torque limit of joint 1"),
    ParamCheck("tau_max2", 0.0, _INF, True, "the torque limit of joint 2"),
    ParamCheck("V_max", 0.0, _INF, True, "the brush capacity"),
    ParamCheck("L_b", 0.0, _INF, True, "the brush length"),
    ParamCheck("h", 0.0, _INF, True, "the brush's hard part"),
    ParamCheck("def_ramp", 0.0, _INF, True, "the landing distance"),
)

#: the PIDs of the painting model by prefix (def_, spd_, q_): discretised by backward Euler at init
#: (kp += ki h: the integral includes this step's error; t_f += h: the filter f_k = (t_f f_{k-1} + h e_k)
#: / (t_f + h)), so that one Euler step of the model's own flow is the discrete controller
PIDS: tuple[str, ...] = ("def", "spd", "q")


def params_fields(layout: PaintingLayout) -> tuple[Parameter, ...]:
    """The fields of ``vgc_params``: the layout's parameters (P order), then the controller's."""
    return (*layout.parameters, *CONTROLLER_PARAMETERS)
