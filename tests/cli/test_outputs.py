"""Outputs: checked before any work, written all or none, never over an input; bad numeric
options and odd output names get one line, not a traceback or a silently wrong file."""

from __future__ import annotations

import random

import pytest
from helpers import frame_values, one_line_error

from bvq import atomic
from bvq.cli import main
from bvq.errors import BvqError
from bvq.pipeline.defaults import DEFAULT_POLICY


def _snapshot(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def test_check_outputs_refuses_before_any_work(tmp_path):
    (tmp_path / "file").write_text("x")
    (tmp_path / "in.json").write_text("{}")
    cases = [
        ({"-o": tmp_path}, None, "is a folder"),
        ({"-o": tmp_path / "no" / "p.json"}, None, "its folder does not exist"),
        ({"-o": tmp_path / "file" / "p.json"}, None, "is a file, not a folder"),
        ({"-o": tmp_path / "a.json", "--log": tmp_path / "a.json"}, None, "is also -o"),
        ({"--json": tmp_path / "in.json"}, {"--policy": tmp_path / "in.json"}, "is also --policy"),
    ]
    for outs, ins, needle in cases:
        with pytest.raises(BvqError, match=needle):
            atomic.check_outputs(outs, ins)
    atomic.check_outputs({"-o": tmp_path / "new.json", "--log": None}, {"--config": None})
    with pytest.raises(BvqError, match="is a file"):
        atomic.check_folder_output("-o", tmp_path / "file" / "fw")
    with pytest.raises(BvqError, match="not a folder"):
        atomic.check_folder_output("-o", tmp_path / "file")
    atomic.check_folder_output("-o", tmp_path / "new" / "deeper")
    assert not (tmp_path / "new").exists()  # checking creates nothing


def test_write_all_is_all_or_none(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(BvqError, match="cannot write"):
        atomic.write_all({tmp_path / "good.txt": "a", tmp_path / "file" / "bad.txt": b"b"})
    assert _snapshot(tmp_path) == ["file"]  # neither the good file nor a temporary one
    atomic.write_all({tmp_path / "a.txt": "é\n", tmp_path / "b.bin": b"\x00"})
    assert (tmp_path / "a.txt").read_bytes() == "é\n".encode() and (tmp_path / "b.bin").read_bytes() == b"\x00"


def test_train_output_clashes_fail_before_training(runner, tmp_path):
    out = tmp_path / "x.json"
    for extra in (["--log", str(out)], ["--plot", str(out)], ["--plot", str(tmp_path / "c.svg")]):
        res = runner.invoke(main, ["train", "--episodes", "2", "-o", str(out), *extra])
        line = one_line_error(res)
        assert "x.json" in line or "c.svg" in line, line
        assert _snapshot(tmp_path) == []
    cfg = tmp_path / "c.toml"
    cfg.write_text("")
    res = runner.invoke(main, ["train", "--episodes", "2", "--config", str(cfg), "-o", str(cfg), "--no-plot"])
    assert "is also --config" in one_line_error(res) and cfg.read_text() == ""


def test_unwritable_output_is_one_line(runner, tmp_path):
    # /proc takes no new files, even for root: the write fails after training, in one line
    res = runner.invoke(main, ["train", "--episodes", "2", "-o", "/proc/bvq-test.json", "--no-plot"])
    assert res.exit_code == 2 and "Traceback" not in res.output + res.stderr
    last = res.stderr.strip().splitlines()[-1]  # after the progress bar
    assert last.startswith("bvq: error: /proc/bvq-test.json: cannot write"), res.stderr
    (tmp_path / "file").write_text("x")
    res = runner.invoke(main, ["export", "--target", "c-header", "-o", str(tmp_path / "file" / "fw")])
    assert "is a file" in one_line_error(res)


def test_evaluate_will_not_overwrite_its_policy(runner, tmp_path):
    pol = tmp_path / "p.json"
    pol.write_bytes(DEFAULT_POLICY.read_bytes())
    res = runner.invoke(main, ["evaluate", "--policy", str(pol), "--trials", "2", "--json", str(pol)])
    assert "is also --policy" in one_line_error(res)
    assert pol.read_bytes() == DEFAULT_POLICY.read_bytes()


def test_replay_names_and_bad_logs(runner, tmp_path):
    from bvq.telemetry.csvlog import CsvLog

    d = tmp_path / "a.b"
    d.mkdir()
    rng = random.Random(1)
    log = CsvLog(d / "log")
    for s in range(50):
        log.write(s * 0.02, frame_values(s, rng))
    log.close()
    res = runner.invoke(main, ["monitor", "--replay", str(d / "log")])
    assert res.exit_code == 0, res.output
    assert (d / "log.png").read_bytes()[:4] == b"\x89PNG"  # beside the log, not "a.png" in the cwd
    res = runner.invoke(main, ["monitor", "--replay", str(d / "log"), "-o", str(d / "log")])
    assert "is also --replay" in one_line_error(res)
    res = runner.invoke(main, ["monitor", "--replay", str(d / "log"), "-o", str(d / "t.jpg")])
    assert "*.png" in one_line_error(res)
    (d / "bin").write_bytes(b"\xff\xfe\x00\x81garbage")
    res = runner.invoke(main, ["monitor", "--replay", str(d / "bin")])
    assert "not a bvq telemetry log" in one_line_error(res)


@pytest.mark.parametrize("args,needle", [
    (["monitor", "-p", "/dev/null", "-d", "nan"], "--duration nan"),
    (["monitor", "-p", "/dev/null", "-d", "1", "--screenshot", "s.bmp"], "--screenshot s.bmp"),
    (["monitor", "-p", "/dev/null", "-d", "1", "-o", "x.png"], "-o is the PNG of --replay"),
    (["export", "--target", "arduino-mega", "-o", "fw", "--stby", "-2"], "pins.stby -2"),
    (["export", "--target", "arduino-mega", "-o", "fw/deep", "--name", "a" * 300], "longer than 63"),
    (["evaluate", "--policy", "", "--trials", "2"], "--policy is empty"),
    (["export", "--target", "c-header", "--policy", "", "-o", "fw"], "--policy is empty"),
])
def test_bad_options_one_line(runner, tmp_path, monkeypatch, args, needle):
    monkeypatch.chdir(tmp_path)
    assert needle in one_line_error(runner.invoke(main, args))
    assert _snapshot(tmp_path) == []


@pytest.mark.parametrize("args", [
    ["hil", "-p", "/dev/null", "--policy", str(DEFAULT_POLICY), "--seed", "-1"],
    ["energy", "report", "--controllers", "classical_bv", "--jobs", "100000"],
    ["experiment", "--quick", "-j", "1000"],
    ["monitor", "-p", "/dev/null", "--frames", "0"],
    ["energy", "report", "--controllers", "classical_bv", "--trials", "100001"],
    ["monitor", "-p", "/dev/null", "-b", "2147483648"],
])
def test_numeric_ranges_are_usage_errors(runner, tmp_path, monkeypatch, args):
    monkeypatch.chdir(tmp_path)
    res = runner.invoke(main, args)
    assert res.exit_code == 2 and "Traceback" not in res.output and "Invalid value" in res.output, res.output


def test_export_and_verify_never_delete_their_input(runner, tmp_path):
    fw = tmp_path / "fw"
    assert runner.invoke(main, ["export", "--target", "c-header", "-o", str(fw)]).exit_code == 0
    pol = fw / "mine.json"
    pol.write_bytes(DEFAULT_POLICY.read_bytes())
    for extra in ([], ["--force"]):
        res = runner.invoke(main, ["export", "--target", "c-header", "--policy", str(pol), "-o", str(fw), *extra])
        assert "which writing the folder would delete" in one_line_error(res)
        assert pol.read_bytes() == DEFAULT_POLICY.read_bytes()
    keep = tmp_path / "keep"
    keep.mkdir()
    (keep / "notes.txt").write_text("mine")
    res = runner.invoke(main, ["verify", "--quick", "--no-firmware", "--keep", str(keep)])
    assert "is not empty" in one_line_error(res) and (keep / "notes.txt").read_text() == "mine"


def test_folder_outputs_must_be_named_real_folders(runner, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "real").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "real")
    for out, needle in ((".", "name the folder"), ("e3/sub/..", "name the folder"), ("", "name the folder"),
                        ("link", "is a symlink")):
        res = runner.invoke(main, ["export", "--target", "c-header", "-o", out])
        assert needle in one_line_error(res), out
    assert _snapshot(tmp_path) == ["link", "real"]
    res = runner.invoke(main, ["experiment", "--quick", "-o", ""])
    assert "name the folder" in one_line_error(res)


@pytest.mark.parametrize("args", [
    ["train", "--episodes", "1", "-o", ""],
    ["train", "--episodes", "1", "-o", "p.json", "--log", ""],
    ["evaluate", "--trials", "2", "--json", ""],
    ["energy", "report", "--controllers", "classical_bv", "--trials", "2", "--json", ""],
    ["monitor", "-p", "/dev/null", "-d", "1", "--csv", ""],
])
def test_an_empty_output_name_is_an_error_not_no_output(runner, tmp_path, monkeypatch, args):
    monkeypatch.chdir(tmp_path)
    assert "is empty" in one_line_error(runner.invoke(main, args))
    assert _snapshot(tmp_path) == []


def test_devices_are_not_input_files(runner, tmp_path):
    for args in (["export", "--target", "c-header", "--policy", "/dev/zero", "-o", str(tmp_path / "fw")],
                 ["train", "--episodes", "1", "--config", "/dev/zero", "-o", str(tmp_path / "p.json")],
                 ["monitor", "--replay", "/dev/zero", "-o", str(tmp_path / "r.png")]):
        assert "a folder or a device" in one_line_error(runner.invoke(main, args))
    assert _snapshot(tmp_path) == []


def test_replay_refuses_nan_values(runner, tmp_path):
    from bvq.telemetry.csvlog import CsvLog

    log = CsvLog(tmp_path / "run.csv")
    rng = random.Random(3)
    for s in range(3):
        log.write(s * 0.02, frame_values(s, rng))
    log.close()
    text = (tmp_path / "run.csv").read_text().splitlines()
    text[2] = ",".join(text[2].split(",")[:-1] + ["nan"])
    (tmp_path / "run.csv").write_text("\n".join(text) + "\n")
    res = runner.invoke(main, ["monitor", "--replay", str(tmp_path / "run.csv")])
    assert "line 3 has a NaN" in one_line_error(res) and not (tmp_path / "run.png").exists()


def test_generated_refuses_what_export_refuses(tmp_path):
    import json

    from bvq.codegen.generated import regenerate_generated
    from bvq.pipeline import policy as pf

    p = pf.load(DEFAULT_POLICY)
    p.config = dict(p.config, sim=dict(p.config["sim"], dt_s=0.01))
    pf.save(p, tmp_path / "p.json")
    with pytest.raises(BvqError, match="trained at a 10 ms control tick"):
        regenerate_generated(tmp_path / "p.json", root=tmp_path / "gen")
    assert not (tmp_path / "gen").exists()
    body = json.loads((tmp_path / "p.json").read_text())
    assert body["config"]["sim"]["dt_s"] == 0.01  # the file was what the test meant


def test_unknown_policy_field_and_quick_plan_are_checked(runner, tmp_path):
    import hashlib
    import json

    body = json.loads(DEFAULT_POLICY.read_text())
    body.pop("sha256")
    body["bogus"] = 1  # signed, so only the field check can catch it
    body["sha256"] = hashlib.sha256(json.dumps(body, sort_keys=True, separators=(",", ":")).encode()).hexdigest()
    (tmp_path / "p.json").write_text(json.dumps(body))
    res = runner.invoke(main, ["export", "--target", "c-header", "--policy", str(tmp_path / "p.json"),
                               "-o", str(tmp_path / "fw")])
    assert "unknown field 'bogus'" in one_line_error(res)
    (tmp_path / "plan.toml").write_text("[quick]\ntrials = 1\n")
    for quick in ([], ["--quick"]):  # a bad [quick] table fails either way, before any work
        res = runner.invoke(main, ["experiment", "--config", str(tmp_path / "plan.toml"), "-o", str(tmp_path / "x"),
                                   *quick])
        assert "trials must be at least 2" in one_line_error(res)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.json", "plan.toml"]
