"""The templates in ``firmware_templates/`` (:mod:`bvq.codegen.render` loads them): none over ~250
lines, as issue 24 asks, and none left over: every file is rendered by an export or included by
one, so a part split off a template and then forgotten is caught."""

from __future__ import annotations

from bvq.boards import get_board, names
from bvq.codegen import render
from bvq.codegen.export import ExportOptions, render_files
from bvq.codegen.online import OnlineOptions
from bvq.pipeline import policy as pf
from bvq.pipeline.defaults import resolve_policy
from bvq.robot import robot_for

TEMPLATES = sorted(render.template_dir().rglob("*.j2"))
MAX_LINES = 250


def test_no_template_is_over_250_lines():
    long = {str(p.relative_to(render.template_dir())): n for p in TEMPLATES
            if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not long, long


def test_every_template_is_rendered_or_included_by_an_export(monkeypatch):
    """The shipped policy for every board with its robot (wheel encoders), learning online and with
    telemetry: the options that pull in every file."""
    env = render.environment()
    loaded = set()
    get_source = env.loader.get_source
    monkeypatch.setattr(env, "cache", None)  # load every template again, includes too
    monkeypatch.setattr(env.loader, "get_source", lambda e, name: loaded.add(name) or get_source(e, name))
    policy = pf.load(resolve_policy(None))
    for board in names():
        robot = robot_for(policy, None, "policy", board=board if get_board(board).ticks else None)
        online = OnlineOptions() if get_board(board).nv is not None or not get_board(board).ticks else None
        render_files(policy, board, ExportOptions(robot=robot, online=online))  # the ATtiny85 cannot learn
    every = {p.relative_to(render.template_dir()).as_posix() for p in TEMPLATES}
    assert every - loaded == set()
