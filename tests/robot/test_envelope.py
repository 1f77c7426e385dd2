"""The envelope (bvq.robot.envelope): its committed profiles, and where ``bvq robot check`` puts one."""

from __future__ import annotations

from pathlib import Path

from click.testing import CliRunner

from bvq.cli import main
from bvq.robot import envelope, load, toml_text
from bvq.robot.profile import validate

ROBOTS = Path(__file__).resolve().parents[2] / "experiments" / "robots"


def test_the_committed_profiles_are_the_envelope_design():
    design = envelope.design()
    assert len(design) >= 12 and len({p.name for p in design}) == len(design)
    assert sorted(f.stem for f in ROBOTS.glob("*.toml")) == sorted(p.name for p in design)
    for p in design:
        assert (ROBOTS / f"{p.name}.toml").read_text() == toml_text(p)
        assert load(ROBOTS / f"{p.name}.toml") == p and not envelope.outside(p)


def test_the_design_covers_the_envelope():
    design = envelope.design()
    for r in envelope.RANGES:  # every range's both ends are met by a corner
        vals = [r.get(p) for p in design]
        assert min(vals) == r.lo and max(vals) == r.hi, r.key
    assert {p.sensors.beam for p in design} == set(envelope.BEAMS)
    assert {p.encoders.kind for p in design} == set(envelope.ENCODERS)
    assert {p.board.name for p in design} == set(envelope.BOARDS)
    assert envelope.sample(3) == envelope.sample(3) != envelope.sample(3, seed=1)


def test_outside_names_every_field_out_of_range():
    p = envelope.design()[0]
    assert envelope.outside(p) == []
    import dataclasses

    wide = dataclasses.replace(p, body=dataclasses.replace(p.body, radius_mm=150.0),
                               drive=dataclasses.replace(p.drive, wheelbase_mm=100.0, max_speed_mps=0.1))
    lines = envelope.outside(validate(wide))
    assert [ln.split(" = ")[0] for ln in lines] == ["body.radius_mm", "drive.max_speed_mps", "drive.wheelbase_mm"]


def test_robot_check_says_inside_or_outside(tmp_path):
    res = CliRunner().invoke(main, ["robot", "check", str(ROBOTS / "inside-03.toml")])
    assert res.exit_code == 0 and "inside the envelope" in res.output and "nearest envelope profile is inside-03" in res.output
    f = tmp_path / "r.toml"
    f.write_text("[drive]\nmax_speed_mps = 1.0\n")
    res = CliRunner().invoke(main, ["robot", "check", str(f)])
    assert res.exit_code == 0 and "outside the envelope" in res.output
    assert "bvq: warning: drive.max_speed_mps = 1 m/s is outside the envelope's 0.15-0.5 m/s" in res.stderr


def test_robot_envelope_writes_the_profiles(tmp_path):
    res = CliRunner().invoke(main, ["robot", "envelope", "-o", str(tmp_path / "robots")])
    assert res.exit_code == 0, res.output
    assert sorted(f.name for f in (tmp_path / "robots").iterdir()) == sorted(f.name for f in ROBOTS.glob("*.toml"))


def test_the_docs_example_of_robot_check_is_what_it_prints(tmp_path):
    """docs/robot.md shows `bvq robot check` on the shipped profile: the same lines, hashes included."""
    doc = (Path(__file__).resolve().parents[2] / "docs" / "robot.md").read_text()
    block = doc[doc.index("```\n# ok: bvq-default") + 4:]
    block = block[:block.index("```")].rstrip()
    assert CliRunner().invoke(main, ["robot", "init", "-o", str(tmp_path / "r.toml")]).exit_code == 0
    res = CliRunner().invoke(main, ["robot", "check", str(tmp_path / "r.toml")])
    assert res.output[res.output.index("# ok:"):].rstrip() == block
