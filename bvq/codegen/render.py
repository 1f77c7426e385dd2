"""The Jinja2 environment for ``firmware_templates/``: strict, so a missing value is an error."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Any

import jinja2

from bvq.errors import BvqError

#: In a wheel the build copies the templates into the package (setup.py) ...
PACKAGED = Path(__file__).resolve().parents[1] / "firmware_templates"
#: ... while a checkout keeps them at its root, beside ``bvq/``, where firmware engineers look.
CHECKOUT = Path(__file__).resolve().parents[2] / "firmware_templates"


def template_dir() -> Path:
    for d in (PACKAGED, CHECKOUT):
        if (d / "bvq_policy.c.j2").is_file():
            return d
    raise BvqError(f"firmware templates not found in {PACKAGED} or {CHECKOUT}: reinstall bvq")


@lru_cache(maxsize=1)
def environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(template_dir())),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )


def render(name: str, context: dict[str, Any]) -> str:
    """Render one template; the result ends in exactly one newline and has no trailing blanks."""
    try:
        text = environment().get_template(name).render(**context)
    except jinja2.UndefinedError as e:
        raise BvqError(f"template {name}: {e.message}") from None
    lines = [ln.rstrip() for ln in text.splitlines()]
    while lines and not lines[-1]:
        lines.pop()
    return "\n".join(lines) + "\n"
