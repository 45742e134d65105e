"""The code generation pipeline, read top to bottom:

symbolic model -> the list of kernels (symbolic/kernels.py) -> backends (C via Jinja, CasADi) -> files.

``generate(out_dir)`` writes the whole ``generated/`` tree; it is deterministic (no timestamps,
versions or absolute paths inside generated files; versions and content hashes go to
``manifest.json``). ``check(out_dir)`` regenerates into a temporary folder and returns the unified
diff against ``out_dir`` (empty when fresh).
"""

from __future__ import annotations

import difflib
import hashlib
import json
import platform
import shutil
import tempfile
from pathlib import Path

from ..model import naming
from ..model.layout import painting_layout
from ..paths import generated_dir
from ..symbolic import kernels as K
from . import c_backend, controller, layout_doc

def units() -> list[tuple[str, str, list, K.HybridSpec | None]]:
    """(unit name, title, kernels, system) for every C translation unit."""
    out: list[tuple[str, str, list, K.HybridSpec | None]] = []
    for model, links in K.ARMS:
        title = "spatial RRR" if links == naming.SPATIAL else f"{links}-link"
        out.append((naming.arm_unit(model, links), f"{title} {model} arm kernels", K.arm_kernels(model, links),
                    None))
    for model, kind in K.PAINTING_MODELS:
        links = naming.ARM_KINDS[kind].links
        out.append((naming.painting_unit(model, kind), f"painting automaton kernels, {links}-link {model} arm"
                    + ("" if kind == naming.DEFAULT_KIND else f" ({kind})"),
                    K.painting_kernels(model, kind), K.painting_system(model, kind)))
    return out


def generate(out_dir: Path | str | None = None, *, casadi: bool = True) -> list[Path]:
    """Write the generated tree into ``out_dir`` (default: the repository's generated/)."""
    out = Path(out_dir) if out_dir is not None else generated_dir()
    c_dir, cas_dir, ext_dir = out / "c", out / "casadi", out / "pyext"
    for d in (c_dir, cas_dir, ext_dir, out / "controller"):
        if d.exists():
            shutil.rmtree(d)
        d.mkdir(parents=True)
    written: list[Path] = []
    arm_units = []
    views: dict[str, c_backend.CKernelView] = {}  # every kernel's view, by name: CSE once per kernel
    for unit, title, kernels, system in units():
        unit_views = [c_backend.view(k) for k in kernels]
        views.update((v.name, v) for v in unit_views)
        written += c_backend.render_views(unit, title, unit_views, c_dir, system)
        if system is None:
            arm_units.append((unit, kernels))
    written.append(c_backend.render_python_extension(arm_units, ext_dir))
    for model, kind in K.PAINTING_MODELS:  # the standalone controller libraries, from the same views
        if kind in controller.KINDS:
            written += controller.render(model, views, out / "controller")
    written.append(_write_kernel_index(out))
    layout_md = out / "LAYOUT.md"
    layout_md.write_text(layout_doc.render([painting_layout(m, k) for m, k in K.PAINTING_MODELS]) + "\n")
    written.append(layout_md)
    if casadi:
        from . import casadi_backend  # CasADi is only needed here

        arm_kernels = [k for model, links in K.ARMS for k in K.arm_kernels(model, links)]
        written += casadi_backend.emit(arm_kernels, cas_dir, "vangogh_casadi")
        # the painting automata's kernels as saved SX Functions (runtime.dynamics.painting_functions)
        written += casadi_backend.save([k for m, kind in K.PAINTING_MODELS for k in K.painting_kernels(m, kind)],
                                     cas_dir)
    written.append(_write_manifest(out, written))
    return written


def _write_kernel_index(out: Path) -> Path:
    """``kernels.json``: every kernel's name, C unit, inputs and output shape, keyed by link model and
    number of links (the arms) or arm kind (the painting models), for the runtime (which never imports
    SymPy) and for readers; the painting models carry their layout (state, parameters, observables with
    units, modes, terminals)."""

    def entries(unit: str, kernels: list) -> dict:
        return {k.name: {"unit": unit, "inputs": [[a.name, len(a.symbols)] for a in k.inputs],
                         "shape": list(k.shape), "doc": k.doc} for k in kernels}

    def quantities(qs) -> list:
        return [[q.name, q.unit] for q in qs]

    index: dict = {"arms": {}, "painting": {}}
    for model, links in K.ARMS:
        unit = naming.arm_unit(model, links)
        index["arms"].setdefault(model, {})[str(links)] = {
            "unit": unit, "kernels": entries(unit, K.arm_kernels(model, links))}
    for model, kind in K.PAINTING_MODELS:
        system, L = K.painting_system(model, kind), painting_layout(model, kind)
        index["painting"].setdefault(model, {})[kind] = {
            "unit": L.unit,
            "system": system.name,
            "modes": [[m.name, m.contact] for m in L.modes],
            "terminals": {t.name: t.code for t in L.terminals},
            "state": quantities(L.states),
            "parameters": quantities(L.parameters),
            "observables": quantities(L.observables),
            "guards": {m.name: [g.doc for g in m.guards] for m in system.modes},
            "kernels": entries(L.unit, K.painting_kernels(model, kind)),
        }
    path = out / "kernels.json"
    path.write_text(json.dumps(index, indent=1, sort_keys=True) + "\n")
    return path


def _write_manifest(out: Path, files: list[Path]) -> Path:
    import jinja2
    import sympy

    versions = {"python": platform.python_version(), "sympy": sympy.__version__, "jinja2": jinja2.__version__}
    try:
        import casadi

        versions["casadi"] = casadi.__version__
    except ImportError:  # pragma: no cover
        pass
    manifest = {
        "generator": "vangogh-codegen",
        "regenerate": "make generate",
        "tools": {"python": versions["python"].rsplit(".", 1)[0], **{k: v for k, v in versions.items() if k != "python"}},
        "files": {str(p.relative_to(out)): hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(files)},
    }
    path = out / "manifest.json"
    path.write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
    return path


def check(out_dir: Path | str | None = None) -> str:
    """Regenerate into a temporary folder; return the unified diff against ``out_dir`` ('' = fresh).

    The manifest's tool versions are not compared (a newer SymPy that prints the same code is fresh)."""
    ref = Path(out_dir) if out_dir is not None else generated_dir()
    with tempfile.TemporaryDirectory(prefix="vangogh-check-") as tmp:
        new = Path(tmp)
        generate(new)
        return _diff_trees(ref, new)


def _tree(root: Path) -> dict[str, Path]:
    return {str(p.relative_to(root)): p for p in sorted(root.rglob("*")) if p.is_file()} if root.is_dir() else {}


def _diff_trees(ref: Path, new: Path) -> str:
    a, b = _tree(ref), _tree(new)
    chunks: list[str] = []
    for rel in sorted(set(a) | set(b)):
        old_text = _comparable(a[rel], rel) if rel in a else []
        new_text = _comparable(b[rel], rel) if rel in b else []
        if old_text != new_text:
            chunks.extend(difflib.unified_diff(old_text, new_text, f"generated/{rel}", f"regenerated/{rel}"))
    return "".join(chunks)


def _comparable(path: Path, rel: str) -> list[str]:
    if rel == "manifest.json":
        data = json.loads(path.read_text())
        data.pop("tools", None)
        return (json.dumps(data, indent=2, sort_keys=True) + "\n").splitlines(keepends=True)
    try:
        return path.read_text().splitlines(keepends=True)
    except UnicodeDecodeError:
        return [hashlib.sha256(path.read_bytes()).hexdigest() + "\n"]
