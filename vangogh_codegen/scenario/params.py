"""Typed parameter sets, one per thesis table, all in SI (docs/MODEL.md).

The dataclasses hold SI values; the thesis's units (N/cm, mm, mL, ...) exist only in scenario files
and overrides (``keys.py``), converted by ``vangogh_codegen.units``. Defaults are the values of the
thesis's chapter 5 base run (S1, thesis 5.1.1): Quanser arm, centre-of-mass links, large hard brush,
alpha = 0.05, mu = 0.2, eta = 0.2, tau = (3.0, 2.6) N m, damping 0.9, all controllers off.

They are views for readers of a scenario; the parameter vector P and the initial state are packed from
the scenario's SI values by the painting layout (``Scenario.hybrid_parameters``, ``model/layout.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from vangogh_codegen.model.naming import MODELS


LinkModel = Literal["point_mass", "centre_of_mass"]

#: The link models of MODEL.md section 1.
LINK_MODELS: tuple[str, ...] = MODELS

# ----------------------------------------------------------------------------------------------
# Table 4.5: arm
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ArmParameters:
    """Planar 2R arm (thesis Table 4.5), SI."""

    robot: str = "quanser"
    """Which Table 4.5 row the values came from: ``"quanser"``, ``"generic"`` (or ``"custom"``)."""
    model: str = "centre_of_mass"
    """Link model: ``"point_mass"`` (mass at the link end) or ``"centre_of_mass"`` (MODEL.md 1)."""
    L1: float = 0.343
    """Length of link 1 (m)."""
    L2: float = 0.267
    """Length of link 2 (m)."""
    m1: float = 1.51
    """Mass of link 1 (kg)."""
    m2: float = 0.873
    """Mass of link 2 (kg)."""
    I1: float = 0.0392
    """Inertia of link 1 about its centre of mass (kg m^2); ignored by the point-mass model."""
    I2: float = 0.00808
    """Inertia of link 2 about its centre of mass (kg m^2); ignored by the point-mass model."""
    g0: float = 9.81
    """Gravity along -y (m/s^2)."""
    kind: str = "planar2"
    """Arm kind of the painting model (``arm.kind``, model/naming.py ARM_KINDS): ``"planar2"`` the
    thesis's arm; a kind with more joints reads their keys (``arm.L3`` ...) by name, not from here."""

    def vector(self) -> np.ndarray:
        """``p = (L1, L2, m1, m2, I1, I2, g0)`` (MODEL.md section 1)."""
        return np.array([self.L1, self.L2, self.m1, self.m2, self.I1, self.I2, self.g0], dtype=float)


#: Table 4.5, SI.
ARMS: dict[str, ArmParameters] = {
    "quanser": ArmParameters("quanser", "centre_of_mass", 0.343, 0.267, 1.51, 0.873, 0.0392, 0.00808),
    "generic": ArmParameters("generic", "centre_of_mass", 1.0, 1.0, 1.0, 1.0, 0.0, 0.0),
}

# ----------------------------------------------------------------------------------------------
# Table 4.1: brush size; Table 4.2: brush type
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BrushSize:
    """Brush hair dimensions and paint capacity (thesis Table 4.1), SI."""

    name: str = "long"
    """Table 4.1 row: ``"long"``, ``"medium"``, ``"short"`` (or ``"custom"``)."""
    length: float = 0.050
    """Brush length L_b (m); thesis mm."""
    width: float = 0.016
    """Brush width b_w (m); thesis mm."""
    thickness: float = 0.016
    """Brush thickness (m); thesis mm. Not used by the planar model."""
    capacity: float = 1.28e-5
    """Paint capacity V_max (m^3); thesis mL."""


#: Table 4.1, SI.
BRUSH_SIZES: dict[str, BrushSize] = {
    "long": BrushSize("long", 0.050, 0.016, 0.016, 1.28e-5),
    "medium": BrushSize("medium", 0.042, 0.013, 0.013, 7.1e-6),
    "short": BrushSize("short", 0.030, 0.008, 0.008, 1.9e-6),
}

#: Table 4.2: hard part h and snubber start a as fractions of the brush length.
H_FRACTION: float = 1 / 5
A_FRACTION: float = 1 / 2


@dataclass(frozen=True)
class BrushType:
    """Brush stiffness (thesis Table 4.2), SI. ``h`` and ``a`` are resolved for the brush length."""

    name: str = "hard"
    """Table 4.2 row: ``"hard"``, ``"medium"``, ``"soft"``."""
    k1: float = 40.0
    """Spring constant (N/m); thesis N/cm (hard 0.4 -> 40 N/m)."""
    k2: float = 50.0
    """Snubber spring constant (N/m); thesis N/cm."""
    b2: float = 100.0
    """Snubber damper constant (N s/m); thesis N s/cm."""
    h: float = 0.010
    """Hard part of the brush (m), L_b/5; the hard point is at deformation L_b - h."""
    a: float = 0.025
    """Deformation at which the snubber engages (m), L_b/2."""


#: Table 4.2 (k1, k2 in N/m; b2 in N s/m).
BRUSH_TYPES: dict[str, tuple[float, float, float]] = {
    "hard": (40.0, 50.0, 100.0),
    "medium": (30.0, 40.0, 100.0),
    "soft": (20.0, 30.0, 100.0),
}

# ----------------------------------------------------------------------------------------------
# Table 4.3: canvas and paint; paint transfer (3.27-3.31)
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CanvasPaint:
    """Canvas position and canvas-paint coefficients (thesis Table 4.3), SI."""

    x: float = 0.408
    """Canvas plane x = x_c (m); thesis 5.1.1 (29 cm / 8 cm from the brush tip in S1 / S2)."""
    alpha: float = 5.0
    """Minimum (wet) viscous friction coefficient (N s/m); thesis N s/cm."""
    mu: float = 20.0
    """Dry viscous friction coefficient (N s/m); thesis N s/cm."""
    eta: float = 2e-4
    """Absorption coefficient (m^2/s); thesis mL/(mm s) (0.2 -> 2e-4)."""


@dataclass(frozen=True)
class PaintTransfer:
    """Stroke-width and deposition factors (thesis 3.27-3.31, 5.1.4, 5.1.5), dimensionless."""

    z_min: float = 1.0
    """Stroke width / brush width with no deformation (1)."""
    z_max: float = 1.5
    """Stroke width / brush width at full deformation (1)."""
    beta_min: float = 0.3
    """Deposition factor of a dry brush (1)."""
    beta_max: float = 1.0
    """Deposition factor of a wet brush (1)."""


# ----------------------------------------------------------------------------------------------
# Table 4.4: robot input and initial state
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RobotInput:
    """Constant joint torques, joint damping (thesis Table 4.4) and the initial joint state, SI."""

    tau1: float = 4.75
    """Constant torque on joint 1 (N m); calibrated, the thesis's 5.1.1 says 3.0 (docs/CALIBRATION.md 2)."""
    tau2: float = 2.05
    """Constant torque on joint 2 (N m); calibrated, the thesis's 5.1.1 says 2.6 (docs/CALIBRATION.md 2)."""
    tau_max1: float = 5.0
    """Torque limit of joint 1 (N m): the total torque is saturated to +-tau_max1 (Table 4.4: 1-5 N m)."""
    tau_max2: float = 5.0
    """Torque limit of joint 2 (N m)."""
    damping: float = 0.9
    """Joint viscous damping d, both joints (N m s/rad)."""
    q1: float = -math.pi / 2
    """Initial angle of joint 1 (rad); thesis deg."""
    q2: float = math.pi / 12
    """Initial angle of joint 2 (rad); thesis deg."""
    dq1: float = 0.0
    """Initial rate of joint 1 (rad/s); thesis deg/s."""
    dq2: float = 0.0
    """Initial rate of joint 2 (rad/s); thesis deg/s."""


# ----------------------------------------------------------------------------------------------
# Controllers (thesis 5.1.4, 5.2, 5.3; MODEL.md "Controllers", P entries 27-53)
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class DeformationRateControl:
    """PID on the deformation rate d(delta)/dt = dx (thesis 5.1.4), force output along +x, SI."""

    enabled: bool = False
    """Switch (P 27, def_on)."""
    rate: float = 0.010
    """Desired deformation rate (m/s) (P 28)."""
    kp: float = 200.0
    """Proportional gain (N s/m) (P 29)."""
    ki: float = 0.0
    """Integral gain (N/m) (P 30)."""
    kd: float = 0.0
    """Derivative gain (N s^2/m) (P 31)."""
    umax: float = 20.0
    """Force saturation (N) (P 32)."""
    kaw: float = 0.0
    """Back-calculation anti-windup gain (m/(N s)) (P 33)."""
    land: float = 0.002
    """Landing rate (m/s) (P 54): the setpoint falls linearly to it within ``ramp`` of the hard point."""
    ramp: float = 0.005
    """Landing distance before the hard point (m) (P 55)."""


@dataclass(frozen=True)
class PaintingSpeedControl:
    """PID on the painting speed v_y (thesis 5.2), task-space y-acceleration output, SI."""

    enabled: bool = False
    """Switch (P 34, spd_on)."""
    vy: float = 0.06
    """Desired painting speed (m/s) (P 35); thesis 5.3: 6 cm/s without the quality loop."""
    kp: float = 50.0
    """Proportional gain (1/s) (P 36); thesis 5.2: Kp = 50."""
    ki: float = 0.0
    """Integral gain (1/s^2) (P 37)."""
    kd: float = 0.0
    """Derivative gain (1) (P 38)."""
    umax: float = 10.0
    """Acceleration saturation (m/s^2) (P 39)."""
    kaw: float = 0.0
    """Back-calculation anti-windup gain (s) (P 40)."""


@dataclass(frozen=True)
class QualityControl:
    """Higher-level PID on stroke quality phi = Vdot / v_y (thesis 5.3), SI.

    Its output u_q (m/s) lowers the painting-speed setpoint and raises the deformation-rate setpoint.
    """

    enabled: bool = False
    """Switch (P 41, q_on)."""
    phi: float = 5e-5
    """Desired quality (m^3/m) (P 42); thesis mL/cm."""
    kp: float = 1e4
    """Proportional gain ((m/s)/(m^3/m)) (P 43); thesis 5.3: Kp = 100 (cm/s)/(mL/cm) -> 1e4."""
    ki: float = 0.0
    """Integral gain ((m/s)/(m^3/m s)) (P 44)."""
    kd: float = 0.0
    """Derivative gain ((m/s) s/(m^3/m)) (P 45)."""
    umax: float = 0.05
    """Output saturation (m/s) (P 46)."""
    kaw: float = 0.0
    """Back-calculation anti-windup gain ((m^3/m)/(m/s)) (P 47)."""
    def_gain: float = 0.1
    """Share of u_q added to the deformation-rate setpoint (1) (P 48)."""
    vy_min: float = 0.01
    """Lowest painting-speed setpoint (m/s) (P 49)."""
    vy_max: float = 0.10
    """Highest painting-speed setpoint (m/s) (P 50)."""
    rate_min: float = 0.0
    """Lowest deformation-rate setpoint (m/s) (P 51)."""
    rate_max: float = 0.020
    """Highest deformation-rate setpoint (m/s) (P 52)."""


@dataclass(frozen=True)
class ApproachControl:
    """Task-space approach controller (thesis 6.1, 6.2; docs/MODEL.md, Approach controller), SI: the brush
    tip reaches the canvas at height ``y`` at ``t = time`` with normal speed ``speed``, along a
    minimum-jerk path from the start configuration (``robot.q1``, ``robot.q2``, rates ``robot.dq1/2``)."""

    enabled: bool = False
    """Switch (P ``ap_on``)."""
    y: float = -0.45
    """The stroke's start height: the arm tip's y at first contact (m) (P ``ap_y``); thesis units cm."""
    speed: float = 0.02
    """Contact speed: the tip's normal (x) speed at first contact (m/s) (P ``ap_v``); cm/s."""
    time: float = 1.0
    """Approach time (s) (P ``ap_T``): first contact at t = time."""
    kp: float = 400.0
    """Task-space position gain (1/s^2) (P ``ap_kp``)."""
    kd: float = 40.0
    """Task-space velocity gain (1/s) (P ``ap_kd``)."""


@dataclass(frozen=True)
class ControlConfig:
    """The controllers (each off by default) and their common derivative filter."""

    deformation: DeformationRateControl = field(default_factory=DeformationRateControl)
    """Deformation-rate PID (thesis 5.1.4)."""
    speed: PaintingSpeedControl = field(default_factory=PaintingSpeedControl)
    """Painting-speed PID (thesis 5.2)."""
    quality: QualityControl = field(default_factory=QualityControl)
    """Quality loop (thesis 5.3)."""
    approach: ApproachControl = field(default_factory=ApproachControl)
    """Approach controller (thesis 6.1, 6.2)."""
    t_f: float = 0.01
    """Derivative filter time constant of all PIDs (s) (P 53)."""


# ----------------------------------------------------------------------------------------------
# Solver settings
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SimSettings:
    """Integrator and event settings of the hybrid simulation, SI."""

    t_max: float = 20.0
    """End time (s); the run ends earlier when the brush is dry."""
    rtol: float = 1e-7
    """Relative tolerance of the integrator (1). At 1e-7 every preset's outputs table agrees with a run
    at 1e-8 to 5e-5 and its events to 5e-7 s, with a third fewer steps (docs/MODEL.md, Numerics)."""
    atol: float = 1e-12
    """Absolute tolerance of the integrator (state units)."""
    dt_out: float = 1e-3
    """Sample interval of the recorded series (s)."""
    h_max: float = 0.0
    """Largest integrator step (s); 0 = unlimited (the C integrator's convention)."""
    event_tol: float = 1e-12
    """Time tolerance of guard (event) location (s)."""
    sing_eps: float = 0.05
    """Singularity guard threshold on ``|sin q2|`` (1); in P as ``sing_eps``."""
    max_samples_mb: float = 256.0
    """Cap on the memory of the samples one run keeps (MB = 2**20 bytes); the sample buffer grows with
    the run (doubling from a first chunk) up to it."""
    on_sample_cap: str = "stop"
    """What a run does at ``max_samples_mb``: ``"stop"`` (status error, its own message) or
    ``"decimate"`` (every other grid sample dropped and the sample interval doubled, as often as needed)."""


__all__ = [
    "ARMS",
    "A_FRACTION",
    "ApproachControl",
    "ArmParameters",
    "BRUSH_SIZES",
    "BRUSH_TYPES",
    "BrushSize",
    "BrushType",
    "CanvasPaint",
    "ControlConfig",
    "DeformationRateControl",
    "H_FRACTION",
    "LINK_MODELS",
    "PaintTransfer",
    "PaintingSpeedControl",
    "QualityControl",
    "RobotInput",
    "SimSettings",
]
