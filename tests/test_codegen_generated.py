"""generated/ is exactly what the shipped default policy exports to, byte for byte."""

import pytest

from bvq.codegen import generated
from bvq.codegen.defaults import DEFAULT_POLICY
from bvq.pipeline import policy as pf
from test_codegen import random_policy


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
    assert [d.name for d in dirs] == ["arduino-mega", "stm32f103", "c-header"]
    assert generated.differences(pf.load(pol), tmp_path / "gen") == []
    (tmp_path / "gen" / "c-header" / "bvq_policy.c").write_text("/* edited */\n")
    assert generated.differences(pf.load(pol), tmp_path / "gen") == ["c-header/bvq_policy.c"]
