"""The unit-spread study (``study = "spread"``): every arm on the nominal robot and the E units,
the odometry arms, the report's IQM figures, a resumed run from the cache, and bad plans."""

from __future__ import annotations

import json

import pytest
from helpers import InlineExecutor

from bvq.errors import BvqError
from bvq.experiments.config import load_plan
from bvq.experiments.experiment import run_experiment
from bvq.experiments.spread_report import LEARNED

SMALL = ('study = "spread"\nunits = 2\nseeds = 2\nepisodes = 4\ntrials = 2\ntune_trials = 2\nonline_episodes = 1\n'
         'odometry_units = 1\ncalibrate_each = 1\nside_mm = 600.0\ntrain_units = 2\n')


def test_the_study_runs_every_arm_and_reports_iqms(tmp_path):
    f = tmp_path / "plan.toml"
    f.write_text(SMALL)
    info = run_experiment(load_plan(f), tmp_path / "out", executor=InlineExecutor(), command="test")
    data = json.loads((tmp_path / "out" / "results.json").read_text())
    t, summ = data["table"], data["summary"]
    assert set(LEARNED) <= set(t) and {"BV", "BV calibrated"} <= set(t)
    assert len(t["nominal"]["nominal"]["success"]) == 2 and len(t["BV"]) == 1 + 2 + 1  # nominal, 2 E, 1 odometry
    for arm in LEARNED:
        m, lo, hi = summ[arm]["success"]
        assert lo <= m <= hi
    assert "odometry calibration" in (tmp_path / "out" / "report.md").read_text().lower()
    again = run_experiment(load_plan(f), tmp_path / "out", executor=InlineExecutor(), command="test")
    assert again["jobs"] == info["jobs"]
    assert json.loads((tmp_path / "out" / "results.json").read_text())["table"] == t  # the cache gives the same


@pytest.mark.parametrize("extra, key", [("units = 0\n", "units"), ('scenario = "moon"\n', "moon"),
                                        ("bogus = 1\n", "bogus")])
def test_a_bad_plan_is_one_line(tmp_path, extra, key):
    f = tmp_path / "plan.toml"
    f.write_text('study = "spread"\n' + extra)
    with pytest.raises(BvqError, match=key):
        load_plan(f)
