"""Scenario files: reading TOML (errors name the file), ``extends``, the bundled presets, writing values.

A scenario file::

    description = "one line shown by `vangogh presets`"
    extends = "s2"            # optional: a preset name, or a path to another .toml (relative to this file)

    [canvas]
    eta = 0.3                 # mL/(mm s)

    [control.speed]
    enabled = true
    vy_cm_s = 6.0

Keys are ``section.key`` (``canvas.eta``, ``control.speed.kp``), in the thesis's units; ``vangogh
presets --keys`` lists them. :func:`load` resolves ``extends`` (a preset name or a path, cycles
refused) and gives the explicit settings; :class:`~vangogh_codegen.scenario.Scenario` validates them.
"""

from __future__ import annotations

import json
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from .keys import KEY_INDEX, SECTIONS
from .text import ScenarioError, shorten, show, suggest

PRESET_DIR = Path(__file__).resolve().parent / "presets"

#: Top-level entries of a scenario file that are not parameters.
META_KEYS: tuple[str, ...] = ("name", "description", "extends")

def _flatten(data: Mapping[str, Any], *, from_text: bool, where: str) -> dict[str, Any]:
    """Nested (TOML-shaped) or dotted mapping -> {key: coerced value}; meta keys are dropped."""
    out: dict[str, Any] = {}

    def walk(prefix: str, d: Mapping[str, Any]) -> None:
        for name, value in d.items():
            full = f"{prefix}.{name}" if prefix else str(name)
            if not prefix and full in META_KEYS:
                continue
            if isinstance(value, Mapping):
                if full not in SECTIONS:
                    secs = [s for s in SECTIONS if "." not in s or prefix]
                    raise ScenarioError(f"{where}unknown section [{shorten(full)}]"
                                        f"{suggest(full, secs, lambda s: f'[{s}]')}; "
                                        f"sections: {', '.join(f'[{s}]' for s in SECTIONS)}")
                walk(full, value)
            elif full in KEY_INDEX:
                try:
                    out[full] = KEY_INDEX[full].coerce(value, from_text=from_text)
                except ScenarioError as exc:  # the value's type: name the file
                    raise ScenarioError(f"{where}{exc}") from None
            elif full in SECTIONS:
                raise ScenarioError(f"{where}[{full}] must be a table, not {show(value)}")
            else:
                raise ScenarioError(f"{where}unknown key {show(full)}"
                                    f"{suggest(full, KEY_INDEX)}; "
                                    "'vangogh presets --keys' lists the keys")

    walk("", data)
    return out


@dataclass(frozen=True)
class Loaded:
    """One scenario mapping with its ``extends`` resolved: name, description, explicit settings."""

    name: str | None
    description: str
    spec: dict[str, Any]


def _meta(data: Mapping[str, Any], name: str, where: str) -> str | None:
    v = data.get(name)
    if v is not None and not isinstance(v, str):
        raise ScenarioError(f"{where}{name} = {show(v)} is not allowed: it must be a string")
    return v


def read_toml(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such scenario file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: cannot read scenario file: {exc}") from None
    return parse_toml(text, str(path))


def parse_toml(text: str, source: str) -> dict[str, Any]:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: malformed TOML: {exc}") from None


def load(data: Mapping[str, Any], *, source: str, base_dir: Path | None,
          chain: tuple[str, ...]) -> Loaded:
    """Resolve ``extends`` and flatten one scenario mapping."""
    where = f"{source}: " if source else ""
    name = _meta(data, "name", where)
    description = _meta(data, "description", where) or ""
    extends = _meta(data, "extends", where)
    own = _flatten(data, from_text=False, where=where)
    if extends is None:
        return Loaded(name, description, own)
    base = load_named(extends, base_dir=base_dir, chain=chain, where=where)
    spec = dict(base.spec)
    spec.update(own)
    return Loaded(name, description or base.description, spec)


def _is_path(ref: str) -> bool:
    return ref.endswith(".toml") or "/" in ref or "\\" in ref


def load_named(ref: str, *, base_dir: Path | None, chain: tuple[str, ...], where: str = "") -> Loaded:
    """Load a preset name or a path (relative to ``base_dir``); ``chain``: the files already open."""
    if _is_path(ref):
        path = Path(ref)
        if not path.is_absolute() and base_dir is not None:
            path = base_dir / path
    else:
        path = preset_path(ref, where=where)
    ident = str(path.resolve())
    if ident in chain:
        raise ScenarioError(f"{where}extends = {json.dumps(ref)} is not allowed: it makes a cycle "
                            f"({' -> '.join(Path(c).stem for c in chain + (ident,))})")
    data = read_toml(path)
    return load(data, source=str(path), base_dir=path.parent, chain=chain + (ident,))


def preset_names() -> list[str]:
    """Names of the bundled presets (the ``presets/*.toml`` stems), sorted."""
    return sorted(p.stem for p in PRESET_DIR.glob("*.toml") if not p.stem.startswith("_"))


def preset_path(name: str, where: str = "") -> Path:
    names = preset_names()
    if name not in names:
        raise ScenarioError(f"{where}unknown preset {show(name)}{suggest(name, names)}; "
                            f"available presets: {', '.join(names)}")
    return PRESET_DIR / f"{name}.toml"



def toml_value(value: Any) -> str:
    """A key's value (or a name, a description) as TOML text; numbers always as floats."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, int):
        return repr(float(value))
    if isinstance(value, (list, tuple)):  # a path: [[y, z], ...]
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return json.dumps(str(value), ensure_ascii=False)


__all__ = ["META_KEYS", "PRESET_DIR", "Loaded", "load", "load_named", "parse_toml", "preset_names",
           "preset_path", "read_toml", "toml_value"]
