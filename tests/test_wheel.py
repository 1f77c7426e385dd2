"""The package installs: a wheel built from this tree, installed into a fresh venv, exports,
verifies and measures firmware from the installed copy alone (templates and harnesses inside).

The venv has no access to this checkout: it is made without system site-packages and the
commands run from an empty folder, and the test checks that ``bvq`` is imported from the venv.
Needs the package index for the dependencies: in CI (CI=true) a failed install fails the test,
elsewhere it skips with pip's reason.
"""

from __future__ import annotations

import subprocess
import sys
import venv
from pathlib import Path

import pytest
from toolchain import in_ci, require, require_file

ROOT = Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.xdist_group("wheel")  # one worker builds the wheel once


def _run(cmd, cwd, timeout=600):
    return subprocess.run([str(c) for c in cmd], cwd=cwd, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    t = tmp_path_factory.mktemp("wheel")
    r = _run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", t / "dist", ROOT], t)
    assert r.returncode == 0, r.stderr[-2000:]
    (whl,) = (t / "dist").glob("bvq-*.whl")
    venv.create(t / "venv", with_pip=True)
    py = t / "venv" / "bin" / "python"
    r = _run([py, "-m", "pip", "install", "-q", whl], t)
    if r.returncode != 0:
        msg = f"cannot install the wheel's dependencies: {r.stderr.strip().splitlines()[-1:]}"
        if in_ci():
            pytest.fail(msg)
        pytest.skip(msg)
    work = t / "work"
    work.mkdir()
    return {"bvq": t / "venv" / "bin" / "bvq", "py": py, "work": work, "whl": whl}


def test_the_wheel_holds_the_templates_and_harnesses(installed):
    import zipfile

    names = set(zipfile.ZipFile(installed["whl"]).namelist())
    templates = {p.relative_to(ROOT).as_posix() for p in (ROOT / "firmware_templates").rglob("*.j2")}
    assert {"bvq/" + p for p in templates} <= names
    assert {"bvq/verify/harness/simavr_runner.c", "bvq/data/default_policy.json", "bvq/boards/uno.py"} <= names


def test_installed_bvq_is_the_wheel_not_this_checkout(installed):
    r = _run([installed["py"], "-c", "import bvq, bvq.codegen.render as r; print(bvq.__file__); print(r.template_dir())"],
             installed["work"])
    assert r.returncode == 0, r.stderr
    mod, templates = r.stdout.split()
    venv_dir = str(installed["py"].parent.parent)
    assert mod.startswith(venv_dir) and templates.startswith(venv_dir), r.stdout
    assert str(ROOT) not in r.stdout


def test_installed_export_for_every_board(installed):
    r = _run([installed["py"], "-c", "from bvq.boards import names; print(' '.join(names()))"], installed["work"])
    for board in r.stdout.split():
        out = installed["work"] / f"fw-{board}"
        r = _run([installed["bvq"], "export", "--target", board, "-o", out], installed["work"])
        assert r.returncode == 0 and "exported" in r.stdout, (board, r.stderr)
        assert any(out.rglob("bvq_policy.c")), board


@pytest.mark.toolchain
def test_installed_verify_and_footprint(installed):
    require("gcc", "avr-gcc", "arduino-builder", "arm-none-eabi-gcc", "qemu-system-arm")
    require_file("/usr/include/simavr/sim_avr.h", "libsimavr-dev")
    r = _run([installed["bvq"], "verify", "--quick", "--no-firmware", "--strict"], installed["work"])
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-1000:]
    assert "FAIL" not in r.stdout and "skipped" not in r.stdout and "simavr atmega328p" in r.stdout
    for board in ("arduino-uno", "stm32f103"):
        r = _run([installed["bvq"], "verify-footprint", "--target", board], installed["work"])
        assert r.returncode == 0 and "measured from" in r.stdout, (board, r.stdout, r.stderr)
