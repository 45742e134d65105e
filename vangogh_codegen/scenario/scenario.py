"""Scenario: a thesis run as validated explicit settings (thesis units) and SI parameter sets.

A scenario is a set of *explicit settings* (``spec``: key -> value, in the thesis's units) on top of
the defaults of the key table (:mod:`.keys`); files, presets and ``extends`` are read by
:mod:`.files`. A Scenario resolves every key, checks the allowed ranges, warns outside the studied
ones, and holds the SI values (:meth:`Scenario.values_si`) and the typed SI views of :mod:`.params`.

Control keys whose unit is not SI carry it in their name (``rate_mm_s``, ``vy_cm_s``, ``phi_ml_cm``,
``umax_cm_s``, ``vy_min_cm_s``, ...); the gains are in the units the key table gives (the quality
loop's in the thesis's (cm/s)/(mL/cm), so its Kp = 100 is written as 100).
"""

from __future__ import annotations

import contextlib
import functools
import json
import types
import warnings
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping

import numpy as np

from vangogh_codegen.model.layout import PaintingLayout, kind_keys, link_lengths, painting_layout
from vangogh_codegen.model.naming import ARM_KINDS
from vangogh_codegen.units import to_si

from . import approach
from .files import load, load_named, parse_toml, preset_names, preset_path, read_toml, toml_value
from .keys import GROUPS, KEY_INDEX, KEYS, SECTIONS, is_unset, key
from .params import (
    ApproachControl,
    ArmParameters,
    BrushSize,
    BrushType,
    CanvasPaint,
    ControlConfig,
    DeformationRateControl,
    PaintingSpeedControl,
    PaintTransfer,
    QualityControl,
    RobotInput,
    SimSettings,
)
from .text import ScenarioError, ScenarioWarning, num_text, show


class Scenario:
    """A validated scenario: explicit settings (thesis units) resolved into SI parameter sets.

    Build one with :meth:`preset`, :meth:`from_toml`, :meth:`from_dict` or :meth:`with_overrides`;
    a Scenario is immutable. Attributes: ``name``, ``description``, ``spec`` (the explicit settings,
    thesis units), the SI dataclasses ``arm``, ``brush_size``, ``brush_type``, ``canvas``, ``paint``,
    ``robot``, ``control``, ``sim``, and ``model`` (the link model).
    """

    __slots__ = ("name", "description", "_spec", "_values", "_si", "arm", "brush_size", "brush_type",
                 "canvas", "paint", "robot", "control", "sim")

    name: str
    description: str
    arm: ArmParameters
    brush_size: BrushSize
    brush_type: BrushType
    canvas: CanvasPaint
    paint: PaintTransfer
    robot: RobotInput
    control: ControlConfig
    sim: SimSettings

    def __init__(self, spec: Mapping[str, Any] | None = None, *, name: str = "custom",
                 description: str = "", _baseline: Mapping[str, Any] | None = None,
                 _quiet: bool = False) -> None:
        """``spec``: flat ``{"canvas.eta": 0.3, ...}`` in thesis units (strictly typed)."""
        clean = {}
        for k, v in dict(spec or {}).items():
            clean[k] = key(k).coerce(v)
        ordered = tuple((k.name, clean[k.name]) for k in KEYS if k.name in clean)
        values: dict[str, Any] = {}
        for k in KEYS:
            values[k.name] = clean[k.name] if k.name in clean else k.default_value(values)
        _check_kind_keys(values)
        for constant in (True, False):
            for k in KEYS:
                k.check(values[k.name], values, constant=constant)
        si = {k.name: k.to_si(values[k.name]) for k in KEYS}
        approach.check(si, values)
        parts = self._build(si)
        s = object.__setattr__
        s(self, "name", str(name))
        s(self, "description", str(description))
        s(self, "_spec", ordered)
        s(self, "_values", tuple(values.items()))
        s(self, "_si", types.MappingProxyType(si))
        for attr, part in parts.items():
            s(self, attr, part)
        if not _quiet:
            self._warn(values, _baseline)

    # -- construction ---------------------------------------------------------------------------
    @staticmethod
    def _build(si: Mapping[str, Any]) -> dict[str, Any]:
        """The typed SI views from the SI values (keys without a target fill none)."""
        groups: dict[str, dict[str, Any]] = {g: {} for g in GROUPS}
        for k in KEYS:
            if k.target is not None:
                group, attr = k.target.rsplit(".", 1)
                groups[group][attr] = si[k.name]
        control = ControlConfig(
            deformation=DeformationRateControl(**groups["control.deformation"]),
            speed=PaintingSpeedControl(**groups["control.speed"]),
            quality=QualityControl(**groups["control.quality"]),
            approach=ApproachControl(**groups["control.approach"]),
            **groups["control"],
        )
        return {
            "arm": ArmParameters(**groups["arm"]),
            "brush_size": BrushSize(**groups["brush_size"]),
            "brush_type": BrushType(**groups["brush_type"]),
            "canvas": CanvasPaint(**groups["canvas"]),
            "paint": PaintTransfer(**groups["paint"]),
            "robot": RobotInput(**groups["robot"]),
            "control": control,
            "sim": SimSettings(**groups["sim"]),
        }

    @staticmethod
    def _warn(values: Mapping[str, Any], baseline: Mapping[str, Any] | None,
              changed_keys: Iterable[str] | None = None) -> None:
        """The warnings of ``values`` that ``baseline`` did not give already (None: all of them);
        ``changed_keys``: the only keys whose values may differ from the baseline's (a shortcut)."""
        def changed(*names: str) -> bool:
            return baseline is None or any(baseline.get(n) != values[n] for n in names)

        some = None if baseline is None or changed_keys is None else set(changed_keys)
        for k in KEYS if some is None else (KEY_INDEX[n] for n in sorted(some & _KEY_ORDER.keys(),
                                                                          key=_KEY_ORDER.__getitem__)):
            msg = k.studied_warning(values[k.name])
            if msg and changed(k.name):
                warnings.warn(msg, ScenarioWarning, stacklevel=4)
        q, d, s = (f"control.{c}.enabled" for c in ("quality", "deformation", "speed"))
        if values[q] and not (values[d] or values[s]) and changed(q, d, s):
            warnings.warn(f"{q} = true has no effect: it acts through the setpoints of the "
                          f"deformation-rate and painting-speed loops, and both are off "
                          f"({d} = false, {s} = false)", ScenarioWarning, stacklevel=4)
        # (each test below asks changed() first: with a baseline and few changed keys, that is what
        # spares the rest)
        if changed("control.approach.enabled", *(f"control.{c}.{k}" for c in ("deformation", "speed")
                                                  for k in ("enabled", "ki"))):
            for msg in approach.handover_warnings(values):
                warnings.warn(msg, ScenarioWarning, stacklevel=4)
        kind = values["arm.kind"]
        links = list(_link_keys(kind))
        if changed("canvas.x", *links, "brush.length"):
            reach = sum(values[n] for n in links) + to_si(values["brush.length"], "mm")
            if values["canvas.x"] >= reach:
                warnings.warn(f"canvas.x = {num_text(values['canvas.x'])} m is beyond the reach of the "
                              f"arm and brush ({' + '.join(links)} + brush.length = {num_text(reach)} m): "
                              "the brush can never touch the canvas", ScenarioWarning, stacklevel=4)
        read = set(kind_keys()[kind])
        if some is not None and not changed("arm.kind"):  # only a changed key can warn anew
            order = _kind_key_order()
            others = (n for n in sorted(some & order.keys(), key=order.__getitem__) if n not in read)
        else:
            others = (n for names in kind_keys().values() for n in names if n not in read)
        for name in others:
            if changed(name, "arm.kind") and values[name] != KEY_INDEX[name].default_value(values):
                what = "an arm without that joint" if name.startswith(("arm.", "robot.")) else "not on this arm"
                warnings.warn(f"{name} has no effect with arm.kind = \"{kind}\" ({what})",
                              ScenarioWarning, stacklevel=4)
                read.add(name)

    @classmethod
    def preset(cls, name: str) -> "Scenario":
        """A bundled preset (``presets/<name>.toml``); see :meth:`presets`."""
        preset_path(name)  # unknown names raise, with a suggestion
        loaded = load_named(name, base_dir=None, chain=())
        return cls(loaded.spec, name=name, description=loaded.description)

    @classmethod
    def presets(cls) -> dict[str, str]:
        """Preset name -> one-line description, sorted by name."""
        out = {}
        for n in preset_names():
            desc = load_named(n, base_dir=None, chain=()).description
            out[n] = desc.strip().splitlines()[0] if desc.strip() else ""
        return out

    @classmethod
    def from_toml(cls, path: str | Path) -> "Scenario":
        """Read a scenario file (thesis units); ``extends`` may name a preset or another file."""
        p = Path(path)
        data = read_toml(p)
        loaded = load(data, source=str(p), base_dir=p.parent,
                       chain=(str(p.resolve()),))
        with _naming(str(p)):
            return cls(loaded.spec, name=loaded.name or p.stem, description=loaded.description)

    @classmethod
    def from_toml_text(cls, text: str, *, source: str = "<string>",
                       base_dir: str | Path | None = None) -> "Scenario":
        """Like :meth:`from_toml`, from TOML text."""
        data = parse_toml(text, source)
        return cls.from_dict(data, base_dir=base_dir, _source=source)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], *, name: str | None = None,
                  base_dir: str | Path | None = None, _source: str = "") -> "Scenario":
        """From a TOML-shaped mapping (sections as sub-dicts) or dotted keys, thesis units.

        Values must have the key's type (a number for a number); use :meth:`with_overrides` for
        strings from a command line.
        """
        if not isinstance(d, Mapping):
            raise ScenarioError(f"a scenario must be a mapping, not {type(d).__name__}")
        loaded = load(d, source=_source, base_dir=Path(base_dir) if base_dir else Path.cwd(),
                       chain=())
        with _naming(_source):
            return cls(loaded.spec, name=name or loaded.name or "custom",
                       description=loaded.description)

    def with_overrides(self, overrides: Mapping[str, Any], *, name: str | None = None) -> "Scenario":
        """A new Scenario with some keys changed (thesis units).

        Strings are parsed to the key's type (``"0.3"``, ``"true"``), so ``--set key=value`` text
        can be passed as is. ``None`` removes an explicit setting (back to its default or selector
        row). Setting a selector (``brush.size``) re-derives the keys it fills unless they are set
        explicitly. Warnings are emitted only for values that changed.
        """
        spec = dict(self._spec)
        for raw_key, value in flatten_overrides(overrides).items():
            k = key(raw_key)
            if value is None:
                spec.pop(k.name, None)
            else:
                spec[k.name] = k.coerce(value, from_text=isinstance(value, str))
        return Scenario(spec, name=name or self.name, description=self.description,
                        _baseline=dict(self._values))

    # -- views ----------------------------------------------------------------------------------
    @property
    def spec(self) -> dict[str, Any]:
        """The explicit settings, key -> value in thesis units (file order)."""
        return dict(self._spec)

    def values(self) -> dict[str, Any]:
        """Every key's resolved value, in thesis units (file order)."""
        return dict(self._values)

    def get(self, name: str) -> Any:
        """One key's resolved value, in thesis units (``get("canvas.eta") == 0.2``)."""
        return dict(self._values)[key(name).name]

    def get_si(self, name: str) -> Any:
        """One key's resolved value, in SI."""
        return self._si[key(name).name]

    def values_si(self) -> Mapping[str, Any]:
        """Every key's resolved value in SI (read-only, file order): floats converted by the key's
        unit, flags as bool, choices as str. Computed once, when the Scenario is built."""
        return self._si

    @property
    def model(self) -> str:
        """Link model: ``"point_mass"`` or ``"centre_of_mass"``."""
        return self.arm.model

    @property
    def kind(self) -> str:
        """Arm kind of the painting model (``arm.kind``): ``"planar2"`` (the thesis's arm), ``"planar3"``."""
        return self.arm.kind

    @property
    def layout(self) -> PaintingLayout:
        """The painting model's layout (``model/layout.py``): what P and the state hold, by name."""
        return painting_layout(self.model, self.kind)

    def hybrid_parameter_dict(self) -> dict[str, float]:
        """P as layout name -> SI value (``L_b``, ``x_c``, ``V_max``, ...), in P order."""
        layout = self.layout
        return dict(zip(layout.parameter_names, layout.pack_parameters(self._si)))

    def hybrid_parameters(self) -> np.ndarray:
        """P, the layout's parameters in order (SI), each read from its scenario key."""
        return np.array(self.layout.pack_parameters(self._si), dtype=float)

    def arm_parameters(self) -> np.ndarray:
        """p = (L1..Ln, m1..mn, I1..In, g0), SI: (L1, L2, m1, m2, I1, I2, g0) for the thesis's arm."""
        return np.array(self.layout.pack_parameters(self._si)[: self.layout.n_arm_parameters], dtype=float)

    def initial_state(self) -> np.ndarray:
        """The layout's initial state: q0 (rad), dq0 (rad/s), V = V_max, every integral 0."""
        return np.array(self.layout.pack_initial_state(self._si), dtype=float)

    # -- writing --------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """TOML-shaped dict of name, description and the explicit settings (thesis units)."""
        out: dict[str, Any] = {"name": self.name}
        if self.description:
            out["description"] = self.description
        for full, value in self._spec:
            *path, leaf = full.split(".")
            d = out
            for p in path:
                d = d.setdefault(p, {})
            d[leaf] = value
        return out

    def to_toml(self) -> str:
        """The scenario as TOML: explicit settings as values, the rest as comments.

        ``Scenario.from_toml`` of the text gives an equal Scenario. Keys at their default or filled
        by a selector are written as comments with their resolved value, so the file lists the
        whole scenario and still follows ``brush.size`` etc. when edited.
        """
        spec = dict(self._spec)
        values = dict(self._values)
        lines = [
            f"# vangogh-codegen scenario {json.dumps(self.name)}. Values in the thesis's units;",
            "# 'vangogh presets --keys' lists every key. Commented keys show resolved defaults.",
            f"name = {toml_value(self.name)}",
        ]
        if self.description:
            lines.append(f"description = {toml_value(self.description)}")
        for section in SECTIONS:
            lines += ["", f"[{section}]"]
            for k in (k for k in KEYS if k.section == section):
                unit = f"  # {k.unit}" if k.unit else ""
                if k.name in spec:
                    lines.append(f"{k.leaf} = {toml_value(spec[k.name])}{unit}")
                else:
                    note = ", ".join(x for x in (k.unit, k.default_doc) if x)
                    shown = "(unset)" if is_unset(values[k.name]) else toml_value(values[k.name])
                    lines.append(f"# {k.leaf} = {shown}" + (f"  # {note}" if note else ""))
        return "\n".join(lines) + "\n"

    # -- identity -------------------------------------------------------------------------------
    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"Scenario is immutable; use with_overrides() (tried to set {name!r})")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Scenario):
            return NotImplemented
        return (self.name, self.description, self._spec) == (other.name, other.description,
                                                              other._spec)

    def __hash__(self) -> int:
        return hash((self.name, self.description, self._spec))

    def __repr__(self) -> str:
        settings = ", ".join(f"{k}={show(v)}" for k, v in self._spec)
        return f"Scenario(name={self.name!r}, {settings})"

    def __reduce__(self) -> tuple[Any, ...]:
        return (_restore, (dict(self._spec), self.name, self.description))


#: key name -> its place in KEYS (the order of the warnings)
_KEY_ORDER = {k.name: i for i, k in enumerate(KEYS)}


@functools.cache
def _kind_key_order() -> dict[str, int]:
    """Every arm kind's keys (kind_keys), each at the place it is first met there (the warnings' order)."""
    return {n: i for i, n in enumerate(dict.fromkeys(n for names in kind_keys().values() for n in names))}


@functools.cache
def _link_keys(kind: str) -> tuple[str, ...]:
    """``link_lengths(kind)``, once per kind (every scenario's warnings read it)."""
    return link_lengths(kind)


def _check_kind_keys(values: Mapping[str, Any]) -> None:
    """Every key the arm kind's layout reads is set (a third joint's keys have no default)."""
    kind = values["arm.kind"]
    models = ARM_KINDS[kind].models
    if models and values["arm.model"] not in models:
        raise ScenarioError(f"arm.model = \"{values['arm.model']}\" is not available with arm.kind = \"{kind}\": "
                            f"its painting model is derived for arm.model = {', '.join(models)}")
    for name in kind_keys()[kind]:
        if is_unset(values[name]):
            k = KEY_INDEX[name]
            raise ScenarioError(f"arm.kind = \"{kind}\" needs {name} ({k.doc}{', ' + k.unit if k.unit else ''}), "
                                "which is not set: set it in the scenario or with --set")


@contextlib.contextmanager
def _naming(source: str) -> Iterator[None]:
    """A range error of a file's values names the file (``source: ...``)."""
    try:
        yield
    except ScenarioError as exc:
        if not source or str(exc).startswith(f"{source}: "):
            raise
        raise ScenarioError(f"{source}: {exc}") from None


def _restore(spec: dict[str, Any], name: str, description: str) -> Scenario:
    return Scenario(spec, name=name, description=description, _quiet=True)


def flatten_overrides(overrides: Mapping[str, Any]) -> dict[str, Any]:
    if not isinstance(overrides, Mapping):
        raise ScenarioError(f"overrides must be a mapping key -> value, not {type(overrides).__name__}")
    out: dict[str, Any] = {}

    def walk(prefix: str, d: Mapping[str, Any]) -> None:
        for name, value in d.items():
            full = f"{prefix}.{name}" if prefix else str(name)
            if isinstance(value, Mapping):
                walk(full, value)
            else:
                out[full] = value

    walk("", overrides)
    return out


__all__ = ["Scenario", "flatten_overrides"]
