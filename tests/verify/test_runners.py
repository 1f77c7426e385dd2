"""One runner per execution kind: the board names it, the registry finds it, nothing else compares
kinds; "Adding a board" (docs/firmware.md) holds for a board of an existing kind (one module) and
for a new kind (its runner and its board module), each added here as an installed plugin would be."""

from __future__ import annotations

import ast
import contextlib
import sys
from pathlib import Path

import pytest

from bvq import boards
from bvq.boards import all_boards, get_board, names
from bvq.codegen.export import export
from bvq.errors import BvqError
from bvq.hil import emulate
from bvq.pipeline import policy as pf
from bvq.pipeline.defaults import resolve_policy
from bvq.verify import bitexact, firmware, runners, sketch
from bvq.verify.runners import builder_for, runner_for
from bvq.verify.runners.qemu import QemuRunner
from bvq.verify.runners.simavr import SimavrRunner

PKG = Path(boards.__file__).resolve().parent.parent

#: a board of an existing kind: the Uno's recipes under another name (one module)
SAME_KIND = '''
from dataclasses import replace
from bvq.boards.uno import UNO
BOARDS = (replace(UNO, name="plug-uno", title="Plug Uno", target=replace(UNO.target, name="plug-uno")),)
'''
#: a board of a new kind, and its runner and builder in the plugin's own runner module
NEW_KIND_BOARD = '''
from dataclasses import replace
from bvq.boards.base import Board, Build, CoreCompiler, Emulator
from bvq.boards.mega2560 import BOARD as MEGA
BOARDS = (Board(name="plug-new", title="Plug New", target=replace(MEGA.target, name="plug-new"), mcu=MEGA.mcu,
                build=Build("plug-build"), emulator=Emulator("plug-emu", package="plug-emu"),
                core_cc=CoreCompiler("gcc", ("-O2",), harness="plug"), encoder_kinds=("quadrature", "none")),)
'''
NEW_KIND_RUNNER = '''
import contextlib
from bvq.verify.runners import Builder, Runner, no_cycles

class PlugRunner(Runner):
    kind = "plug-emu"
    def where(self, board): return "plug"
    def program(self, board, core, work): return core
    def decisions(self, board, program, work, v): return no_cycles(b"")
    def ticks(self, board, program, work, seq): return no_cycles(b"")
    def learner(self, board, src, stream, work): return no_cycles(b"")
    @contextlib.contextmanager
    def serve(self, board, elf, work, mv):
        yield f"pty-of-{elf.name}"

class PlugBuilder(Builder):
    kind = "plug-build"
    def build(self, board, export_dir, name, work):
        return next(export_dir.glob("bvq_policy.c"))

RUNNERS = (PlugRunner(),)
BUILDERS = (PlugBuilder(),)
'''


@contextlib.contextmanager
def plugin(tmp_path: Path, monkeypatch, files: dict[str, str], groups: dict[str, dict[str, str]]):
    """A package in ``tmp_path`` on sys.path with a dist-info naming its entry points, as
    ``pip install`` leaves one; the registries are read afresh, and again after."""
    pkg = tmp_path / "bvqplug"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    for name, text in files.items():
        (pkg / f"{name}.py").write_text(text)
    info = tmp_path / "bvqplug-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: bvqplug\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("".join(
        f"[{g}]\n" + "".join(f"{k} = {v}\n" for k, v in eps.items()) for g, eps in groups.items()))
    with monkeypatch.context() as mp:
        mp.syspath_prepend(str(tmp_path))
        _forget()
        try:
            yield
        finally:
            mp.undo()
            _forget()


def _forget() -> None:
    for m in [m for m in sys.modules if m == "bvqplug" or m.startswith("bvqplug.")]:
        del sys.modules[m]
    boards._registry.cache_clear()
    runners._registry.cache_clear()


def test_every_emulated_board_names_a_runner_and_a_builder():
    for b in all_boards():
        if b.emulator is not None:
            assert runner_for(b).kind == b.emulator.kind and builder_for(b).kind == b.build.kind
    assert isinstance(runner_for(get_board("arduino-mega")), SimavrRunner)
    assert isinstance(runner_for(get_board("stm32f103")), QemuRunner)
    assert runners.host_runner().label(None) == "host gcc"


def test_a_board_without_an_emulator_or_a_known_kind_is_an_error():
    with pytest.raises(BvqError, match="c-header has no emulator"):
        runner_for(get_board("c-header"))
    from dataclasses import replace

    odd = replace(get_board("stm32f103"), name="odd")
    with pytest.raises(BvqError, match="odd: no runner for emulator kind 'renode'"):
        runner_for(replace(odd, emulator=replace(odd.emulator, kind="renode")))
    with pytest.raises(BvqError, match="odd: no builder for build kind 'platformio'"):
        builder_for(replace(odd, build=replace(odd.build, kind="platformio")))


def test_a_runner_module_must_define_runners(tmp_path, monkeypatch):
    with plugin(tmp_path, monkeypatch, {"empty": "X = 1\n"}, {"bvq.runners": {"empty": "bvqplug.empty"}}):
        with pytest.raises(BvqError, match="runner module empty .* must define RUNNERS or BUILDERS"):
            runners.discover()


@pytest.mark.parametrize("text,message", [
    ("from bvq.verify.runners.simavr import SimavrRunner\nRUNNERS = (SimavrRunner(),)\n",
     "two runners are of kind 'simavr'"),
    ("from bvq.verify.runners.make import MakeBuilder\nclass B(MakeBuilder):\n    kind = ''\nBUILDERS = (B(),)\n",
     "must define RUNNERS or BUILDERS, .* with a kind"),
])
def test_a_runner_plugin_may_not_take_a_kind_twice_or_none(tmp_path, monkeypatch, text, message):
    with plugin(tmp_path, monkeypatch, {"dup": text}, {"bvq.runners": {"dup": "bvqplug.dup"}}):
        with pytest.raises(BvqError, match=message):
            runners.discover()


def test_a_board_of_an_existing_kind_is_one_module(tmp_path, monkeypatch):
    pol = pf.load(resolve_policy(None))
    with plugin(tmp_path, monkeypatch, {"board": SAME_KIND}, {"bvq.boards": {"plug": "bvqplug.board"}}):
        assert "plug-uno" in names()
        b = get_board("plug-uno")
        _, _, files = export(pol, "plug-uno", tmp_path / "out")
        assert "bvq_robot/bvq_robot.ino" in files
        assert isinstance(runner_for(b), SimavrRunner) and builder_for(b).kind == "arduino"
        assert b in sketch.sketch_boards()  # the sketch check runs it in simavr
        assert any(b in group for _, group in bitexact.pipeline_groups())
    assert "plug-uno" not in names()


def test_a_new_kind_is_its_runner_and_its_board_module(tmp_path, monkeypatch):
    pol = pf.load(resolve_policy(None))
    groups = {"bvq.boards": {"plug": "bvqplug.board"}, "bvq.runners": {"plug": "bvqplug.runner"}}
    with plugin(tmp_path, monkeypatch, {"board": NEW_KIND_BOARD, "runner": NEW_KIND_RUNNER}, groups):
        b = get_board("plug-new")
        out, _, files = export(pol, "plug-new", tmp_path / "out")
        assert "bvq_policy.c" in files
        assert runner_for(b).kind == "plug-emu" and runner_for(b).label(b) == "gcc -Os, plug"
        assert firmware.build(b, out, "x", tmp_path / "build").name == "bvq_policy.c"
        with emulate.running(b, pol, tmp_path / "emu") as port:  # what bvq emulate runs
            assert port == "pty-of-bvq_policy.c"
        assert b in bitexact.emulated_boards(all_boards())
    with pytest.raises(BvqError, match="unknown board 'plug-new'"):
        get_board("plug-new")


#: what an execution or build kind is called: a comparison with one of these is a dispatch
KINDS = {"simavr", "qemu", "host", "arduino", "make"}


def kind_comparisons(path: Path) -> list[str]:
    """``line: code`` of every comparison with a kind name, or of an ``.emulator.kind`` /
    ``.build.kind`` compared or used as a key, in one module."""
    tree = ast.parse(path.read_text(), str(path))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            sides = [node.left, *node.comparators]
            if any(isinstance(x, ast.Constant) and x.value in KINDS for x in sides) or any(map(_is_kind, sides)):
                out.append(f"{node.lineno}: {ast.unparse(node)}")
        elif isinstance(node, ast.Subscript) and _is_kind(node.slice):
            out.append(f"{node.lineno}: {ast.unparse(node)}")
    return out


def _is_kind(node) -> bool:
    return (isinstance(node, ast.Attribute) and node.attr == "kind" and isinstance(node.value, ast.Attribute)
            and node.value.attr in ("emulator", "build"))


def outside_runners() -> list[Path]:
    return [p for p in sorted(PKG.rglob("*.py"))
            if not p.is_relative_to(PKG / "boards") and not p.is_relative_to(PKG / "verify" / "runners")]


def test_no_kind_is_compared_outside_the_runners_and_the_board_modules():
    bad = {str(p.relative_to(PKG.parent)): found for p in outside_runners() if (found := kind_comparisons(p))}
    assert not bad, bad


def test_the_kind_grep_finds_a_dispatch(tmp_path):
    f = tmp_path / "m.py"
    f.write_text('def f(b, T):\n    if b.emulator.kind == "x":\n        pass\n    return "qemu" != b, T[b.build.kind], '
                 'f"{b.emulator.kind}"\n')
    assert [x.split(":")[0] for x in kind_comparisons(f)] == ["2", "4", "4"]
    assert len(outside_runners()) > 100 and not any("runners" in p.parts for p in outside_runners())
