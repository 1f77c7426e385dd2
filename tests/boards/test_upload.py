"""The project files an export writes for other tools, read as those tools read them: sketch.yaml
as YAML with arduino-cli's sketch project file rules (profiles, a pinned platform, a
default_profile), platformio.ini with PlatformIO's own parser settings and checks
(``platformio/project/config.py``: ``ConfigParser(inline_comment_prefixes=("#", ";"))``; every env
of ``default_envs`` exists; an option PlatformIO does not know is a warning). Neither tool runs here
(arduino-cli is not packaged by Debian 12, PlatformIO fetches its platforms from its own registry)."""

from __future__ import annotations

import configparser
import re
from pathlib import PurePosixPath

import pytest
from toolchain import require_module

from bvq.boards import all_boards
from bvq.codegen.export import render_files
from bvq.pipeline.defaults import resolve_policy
from bvq.pipeline import policy as pf

FLASHABLE = [b for b in all_boards() if b.upload is not None]
#: the PlatformIO options these files use, as platformio/project/options.py names them
#: (``board_*`` in an env is always allowed: board overrides)
PIO_OPTIONS = {"platformio": {"src_dir", "default_envs"},
               "env": {"platform", "board", "framework", "upload_protocol", "upload_speed", "monitor_speed",
                       "build_flags"}}
#: a profile name arduino-cli accepts
PROFILE_NAME = re.compile(r"[A-Za-z0-9_.-]+\Z")


@pytest.fixture(scope="module")
def exports():
    pol = pf.load(resolve_policy(None))
    return {b.name: render_files(pol, b.name)[0] for b in FLASHABLE}


def _one(files: dict[str, str], name: str) -> tuple[PurePosixPath, str]:
    found = [(PurePosixPath(k), v) for k, v in files.items() if PurePosixPath(k).name == name]
    assert len(found) == 1, sorted(files)
    return found[0]


@pytest.mark.parametrize("board", FLASHABLE, ids=lambda b: b.name)
def test_platformio_ini_parses_as_platformio_reads_it(board, exports):
    files = exports[board.name]
    where, text = _one(files, "platformio.ini")
    cp = configparser.ConfigParser(inline_comment_prefixes=("#", ";"))
    cp.read_string(text)
    envs = [s[4:] for s in cp.sections() if s.startswith("env:")]
    assert envs == [board.name]
    assert cp.get("platformio", "default_envs").split(", ") == envs
    env = cp[f"env:{board.name}"]
    assert re.fullmatch(r"platformio/(atmelavr|ststm32)@\d+\.\d+\.\d+", env["platform"])  # pinned, exactly
    assert env["platform"] == board.upload.pio_platform and env["board"] == board.upload.pio_board
    for section in cp.sections():
        scope = section.split(":", 1)[0]
        for option in cp.options(section):
            assert option in PIO_OPTIONS[scope] or (scope == "env" and option.startswith("board_")), (section, option)
    src = where.parent / cp.get("platformio", "src_dir")
    here = {PurePosixPath(k).parent for k in files}
    assert src in here and any(PurePosixPath(k).suffix in (".ino", ".c") and PurePosixPath(k).parent == src
                               for k in files)
    if "board_build.ldscript" in env:
        assert str(where.parent / env["board_build.ldscript"]) in files


@pytest.mark.parametrize("board", [b for b in FLASHABLE if b.build and b.build.fqbn], ids=lambda b: b.name)
def test_sketch_yaml_is_a_pinned_arduino_cli_project_file(board, exports):
    require_module("yaml", "test")
    import yaml  # deferred: PyYAML comes with the test extras (distributed needs it)

    where, text = _one(exports[board.name], "sketch.yaml")
    doc = yaml.safe_load(text)
    assert set(doc) == {"profiles", "default_profile"}
    name = doc["default_profile"]
    assert PROFILE_NAME.match(name) and name in doc["profiles"]
    prof = doc["profiles"][name]
    assert prof["fqbn"] == board.build.fqbn
    assert [p["platform"] for p in prof["platforms"]] == [board.upload.core]
    assert re.fullmatch(r"arduino:avr \(\d+\.\d+\.\d+\)", board.upload.core)  # a version, not a range
    assert f"{where.parent.name}/{where.parent.name}.ino" in exports[board.name]  # beside the sketch

