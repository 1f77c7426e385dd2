"""generated/ is exactly what the shipped default policy exports to, byte for byte."""

import doctest

import pytest
from helpers import random_policy

from bvq.boards import names
from bvq.codegen import cemit, generated, telemetry
from bvq.pipeline import policy as pf
from bvq.pipeline.defaults import DEFAULT_POLICY


def test_generated_matches_default_policy():
    if not DEFAULT_POLICY.is_file():
        pytest.skip(f"no shipped default policy yet at {DEFAULT_POLICY}; "
                    "run `python -m bvq.codegen.generated` when it lands")
    diff = generated.differences(pf.load(DEFAULT_POLICY))
    assert not diff, f"generated/ is stale, rerun `python -m bvq.codegen.generated`: {diff[:10]}"


def test_regenerate_round_trip(tmp_path):
    pol = tmp_path / "p.json"
    pf.save(random_policy(seed=8), pol)
    dirs = generated.regenerate_generated(pol, tmp_path / "gen")
    assert [d.name for d in dirs] == list(names())  # one folder per board in the registry
    assert generated.differences(pf.load(pol), tmp_path / "gen") == []
    (tmp_path / "gen" / "c-header" / "bvq_policy.c").write_text("/* edited */\n")
    assert generated.differences(pf.load(pol), tmp_path / "gen") == ["c-header/bvq_policy.c"]


def test_generated_lines_fit_a_phone():
    """House rule: no line of the committed export is over 80 columns."""
    long = [f"{p.relative_to(generated.GENERATED)}:{i}: {len(ln)}"
            for p in sorted(generated.GENERATED.rglob("*")) if p.is_file()
            for i, ln in enumerate(p.read_text().splitlines(), 1) if len(ln) > 80]
    assert not long, long


def test_telemetry_header_wraps_every_comment():
    assert doctest.testmod(telemetry).failed == 0
    long = [ln for ln in telemetry.render_telemetry_header().splitlines() if len(ln) > cemit.WIDTH]
    assert not long, long
