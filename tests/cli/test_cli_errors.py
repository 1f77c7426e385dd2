"""Every bad input to ``bvq train`` / ``bvq evaluate``: one line, non-zero exit, no output file."""

from __future__ import annotations

import json

import pytest
from helpers import one_line_error, policy_at_tick

from bvq.cli import main
from bvq.pipeline import policy as pf


def _toml(tmp_path, text: str):
    p = tmp_path / "c.toml"
    p.write_text(text)
    return str(p)


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--scenario", "lunar"], "unknown scenario 'lunar'"),
        (["--variant", "magic"], "unknown variant 'magic'"),
        (["--config", "BAD_TOML_KEY"], "maze.bogus is not a known setting"),
        (["--config", "IMPOSSIBLE"], "maze.density"),
        (["--config", "NOT_TOML"], "not valid TOML"),
        (["--config", "BAD_VALUE"], "maze.clearance_m"),
    ],
)
def test_train_bad_input(runner, tmp_path, args, needle):
    texts = {
        "BAD_TOML_KEY": "[maze]\nbogus = 1\n",
        "IMPOSSIBLE": "[maze]\ndensity = 1.0\n",
        "NOT_TOML": "[maze\n",
        "BAD_VALUE": "[maze]\nclearance_m = 0.01\n",
    }
    args = [_toml(tmp_path, texts[a]) if a in texts else a for a in args]
    out = tmp_path / "p.json"
    res = runner.invoke(main, ["train", "--episodes", "2", "-o", str(out), "--log", str(tmp_path / "l.csv"), *args])
    assert needle in one_line_error(res)
    assert sorted(p.name for p in tmp_path.iterdir()) == (["c.toml"] if "c.toml" in " ".join(args) else [])


def test_train_missing_output_folder(runner, tmp_path):
    res = runner.invoke(main, ["train", "--episodes", "2", "-o", str(tmp_path / "no" / "p.json")])
    assert "folder does not exist" in one_line_error(res)
    assert not (tmp_path / "no").exists()


def _good_policy(tmp_path):
    p = pf.Policy(q=[[0.0, 0.1, 0.0, 0.0] for _ in range(40)])
    path = tmp_path / "good.json"
    pf.save(p, path)
    return path


@pytest.mark.parametrize(
    "mangle,needle",
    [
        (lambda t: t[: len(t) // 2], "corrupt or truncated"),
        (lambda t: t.replace('"version": 2', '"version": 7'), "version 7"),
        (lambda t: t.replace("0.1", "NaN", 1), "non-finite"),
        (lambda t: t.replace("0.1", "0.2", 1), "checksum mismatch"),
        (lambda t: "", "corrupt or truncated"),
    ],
)
def test_evaluate_bad_policy(runner, tmp_path, mangle, needle):
    path = _good_policy(tmp_path)
    path.write_text(mangle(path.read_text()))
    js = tmp_path / "e.json"
    res = runner.invoke(main, ["evaluate", "--policy", str(path), "--trials", "2", "--json", str(js)])
    assert needle in one_line_error(res)
    assert not js.exists()


def test_evaluate_missing_policy_and_bad_scenario(runner, tmp_path):
    res = runner.invoke(main, ["evaluate", "--policy", str(tmp_path / "none.json"), "--trials", "2"])
    assert "no such policy file" in one_line_error(res)
    path = _good_policy(tmp_path)
    res = runner.invoke(main, ["evaluate", "--policy", str(path), "--scenario", "lunar", "--trials", "2"])
    assert "unknown scenario" in one_line_error(res)
    res = runner.invoke(main, ["evaluate", "--policy", str(path), "--trials", "2",
                               "--config", _toml(tmp_path, "[maze]\ndensity = 1.0\n")])
    assert "maze.density" in one_line_error(res)


def test_evaluate_wrong_shape_policy(runner, tmp_path):
    path = _good_policy(tmp_path)
    body = json.loads(path.read_text())
    body["encoder"] = "paper-contact"  # 80 states expected, 40 stored
    body.pop("sha256")
    import hashlib

    body["sha256"] = hashlib.sha256(json.dumps(body, sort_keys=True, separators=(",", ":")).encode()).hexdigest()
    path.write_text(json.dumps(body))
    res = runner.invoke(main, ["evaluate", "--policy", str(path), "--trials", "2"])
    assert "is not 80x4" in one_line_error(res)


@pytest.mark.parametrize("args,needle", [
    (["--max-steps", "0"], "--max-steps 0: config: max_steps must be within [1, 100000]"),
    (["--scenario", "lunar"], "unknown scenario 'lunar'"),
])
def test_hil_bad_input_fails_before_the_port_opens(runner, args, needle):
    """The port does not exist: a bad value must be what is reported, not the missing port."""
    from bvq.pipeline.defaults import DEFAULT_POLICY

    r = runner.invoke(main, ["hil", "--port", "/dev/bvq-no-such-port", "--policy", str(DEFAULT_POLICY), *args])
    assert needle in one_line_error(r)




def test_a_policy_runs_only_at_the_tick_it_was_trained_at(runner, tmp_path):
    """A table learned at 10 ms would drive differently at 20 ms: evaluate and hil refuse it,
    evaluate takes it in a world at its own tick."""
    path = policy_at_tick(tmp_path, 0.01)
    res = runner.invoke(main, ["evaluate", "--policy", str(path), "--trials", "2"])
    assert "trained at a 10 ms control tick but this world runs at 20 ms" in one_line_error(res)
    r = runner.invoke(main, ["hil", "--port", "/dev/bvq-no-such-port", "--policy", str(path)])
    assert "but the board's firmware runs at 20 ms" in one_line_error(r)
    ok = runner.invoke(main, ["evaluate", "--policy", str(path), "--trials", "2",
                              "--config", _toml(tmp_path, "dt_s = 0.01\n")])
    assert ok.exit_code == 0, ok.output + ok.stderr
