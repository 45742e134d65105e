"""The Jinja environment of the emitters, loaded from the repository's ``templates/`` folder."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import jinja2

from ..paths import templates_dir


@cache
def environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(templates_dir())),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )


def template_path(name: str) -> Path:
    return templates_dir() / name
