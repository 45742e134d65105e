"""Software in the loop: the C controller library drives the compiled hybrid simulation as its plant.

``sil(scenario)`` runs one stroke in one C call: the plant is the scenario's painting model with its
continuous loops switched off (the layout's ``LOOP_SWITCHES``); every 1 / ``control.rate_hz`` seconds the
integrator calls the SIL adaptor (``runtime/c/sil/vgc_sil.c``, compiled with the controller library),
which reads the plant's joint angles, quantises them to ``robot.encoder_counts`` counts per revolution
with a seeded Gaussian noise of ``robot.noise_deg``, calls ``vgc_step`` and writes the torques into the
plant's tau1, tau2, held until the next call (zero-order hold). The result is a ``SimulationResult`` of
the plant, with the same outputs as ``simulate``'s (docs/CONTROLLER.md).
"""

from __future__ import annotations

import ctypes
import math

from .model.naming import DEFAULT_KIND
from .results.series import phi_share_within
from .runtime import controller as rc
from .runtime.errors import SimulationError
from .runtime.inputs import CHook
from .runtime.simulate import simulate
from .scenario import ScenarioError
from .units import to_si

def _whole(scenario, key: str) -> int:
    v = float(scenario.get(key))
    if v != math.floor(v):
        raise ScenarioError(f"{key} = {v:g} is not allowed: it must be a whole number")
    return int(v)


def plant_scenario(scenario):
    """The plant: ``scenario`` with its continuous loops off, the approach controller's too (the torques
    come from the C controller, which runs them all)."""
    return scenario.with_overrides({k: False for k in scenario.layout.loop_switch_keys}, name=scenario.name)


class SilHook:
    """The SIL adaptor's state for one run (owned here: the C library allocates nothing) and its hook."""

    def __init__(self, scenario):
        if scenario.kind != DEFAULT_KIND:
            raise ScenarioError(f"arm.kind = {scenario.kind!r}: the C controller library is written for the "
                                f"{DEFAULT_KIND!r} arm (the thesis's 2-link arm) only")
        self.model = scenario.model
        self.lib = rc.sil_library(self.model)
        lib = self.lib
        lib.vgc_sil_size.restype = ctypes.c_long
        lib.vgc_sil_setup.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_double, ctypes.c_double,
                                      ctypes.c_double, ctypes.POINTER(ctypes.c_double)]
        lib.vgc_sil_setup.restype = ctypes.c_int
        lib.vgc_sil_status.argtypes, lib.vgc_sil_status.restype = [ctypes.c_void_p], ctypes.c_int
        lib.vgc_sil_status_time.argtypes, lib.vgc_sil_status_time.restype = [ctypes.c_void_p], ctypes.c_double
        lib.vgc_sil_calls.argtypes, lib.vgc_sil_calls.restype = [ctypes.c_void_p], ctypes.c_long
        _, state_t = rc.structures(self.model)
        lib.vgc_sil_controller.argtypes = [ctypes.c_void_p]
        lib.vgc_sil_controller.restype = ctypes.POINTER(state_t)
        self.counts = _whole(scenario, "robot.encoder_counts")
        self.seed = _whole(scenario, "robot.noise_seed")
        self.noise = to_si(float(scenario.get("robot.noise_deg")), "deg")
        values = rc.params_values(scenario.layout, scenario.values_si())
        self.params = rc.make_params(self.model, values)
        self.rate = float(scenario.get("control.rate_hz"))
        # 16-byte aligned storage of vgc_sil_size() bytes
        self._mem = (ctypes.c_double * ((lib.vgc_sil_size() + 15) // 8))()
        self.user = ctypes.addressof(self._mem)
        # the parameters checked once before the run (the same vgc_init the run's setup calls)
        rc.Controller(self.model, values, sil=True)

    def attach(self, layout, P) -> None:
        """Point the adaptor at the run's own P (called by the integrator's caller before the run)."""
        self._P = P
        code = self.lib.vgc_sil_setup(self.user, ctypes.byref(self.params), float(self.counts), self.noise,
                                      float(self.seed), P.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))
        if code != rc.STATUS["VGC_OK"]:  # checked before (Controller), so only a changed library gets here
            raise ScenarioError(rc.init_error(self.lib, self.model, self.controller, code))

    def hook(self) -> CHook:
        fn = ctypes.cast(self.lib.vgc_sil_hook, ctypes.c_void_p).value
        return CHook(fn=fn, user=self.user, period=1.0 / self.rate, keep=(self, self._mem, self.lib),
                     attach=self.attach)

    @property
    def controller(self):
        return self.lib.vgc_sil_controller(self.user).contents

    @property
    def status(self) -> tuple[int, float]:
        return int(self.lib.vgc_sil_status(self.user)), float(self.lib.vgc_sil_status_time(self.user))

    @property
    def calls(self) -> int:
        return int(self.lib.vgc_sil_calls(self.user))


def _stop_reason(adaptor: SilHook, code: int) -> str:
    if code == rc.STATUS["VGC_ERR_RATE"]:
        ratio = float(adaptor.controller.loop_ratio)
        return (f"at the first contact the sampled deformation-rate loop would be unstable at "
                f"control.rate_hz = {adaptor.rate:g} Hz: def_kp h / m_x = {ratio:.3g} >= 2 (h the period, m_x "
                f"the arm's task-space mass along the canvas normal), so the controller refused to run it; "
                f"raise control.rate_hz to {adaptor.rate * ratio / 1.8:.0f} Hz or more, or lower "
                "control.deformation.kp")
    return rc.STATUS_TEXT.get(code, f"status {code}")


def sil(scenario, *, check: bool = True, dt_out: float | None = None, series: bool = True):
    """One stroke of ``scenario`` with the C controller in the loop (see the module's doc); raises
    ``SimulationError`` (with ``.result``) like ``simulate`` when it cannot finish, and names the
    controller's reason when the controller stopped it (``check=False``: the result is returned)."""
    adaptor = SilHook(scenario)
    plant = plant_scenario(scenario)
    result = simulate(plant, check=False, dt_out=dt_out, series=series, inputs=adaptor.hook())
    code, t = adaptor.status
    result.stats["controller_steps"] = int(adaptor.controller.steps)
    result.stats["controller_rate_hz"] = adaptor.rate
    if code:
        result.message = f"the C controller stopped the run at t = {t:.4f} s: " + _stop_reason(adaptor, code)
    if check and not result.ok:
        raise SimulationError(result.message, result)
    return result


#: the outputs compared with the continuous run's (relative): every number but the quality's spread,
#: which is compared through the band phi keeps (phi_in_band)
def compared_outputs(outputs: dict) -> list[str]:
    return [k for k, v in outputs.items() if isinstance(v, float) and not isinstance(v, bool)
            and k != "paint_quality_cv"]


def deviations(result, reference) -> dict[str, float]:
    """Each compared output's relative deviation from ``reference``'s (e.g. the continuous run's)."""
    a, b = result.outputs, reference.outputs
    return {k: abs(a[k] - b[k]) / abs(b[k]) for k in compared_outputs(b)
            if isinstance(a.get(k), float) and b[k] != 0}


def phi_in_band(result, band: float = 0.05) -> float:
    """The share of the stroke's length over which phi is within ``band`` of its setpoint (q_phi)."""
    return phi_share_within(result.series, result.params["q_phi"], band)
