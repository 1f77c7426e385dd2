"""The variant sweep behind docs/training.md: one tiny run, its resume, its figure, a bad name."""

import json

import pytest

from bvq.experiments import sweep


def test_sweep_writes_rows_resumes_and_draws(tmp_path, capsys):
    out = tmp_path / "runs"
    fig = tmp_path / "curves.png"
    argv = ["--episodes", "3", "--trials", "2", "--jobs", "1", "--out", str(out), "--figure", str(fig), "paper"]
    sweep.main(argv)
    first = capsys.readouterr().out
    row = json.loads((out / "paper.eval.json").read_text())
    assert row["variant"] == "paper" and set(row) >= {"float", "int8", "train_wall_s"}
    assert "| `paper` | 40x4 |" in first
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    policy = (out / "paper.json").read_bytes()
    (out / "paper.json").write_text("stale")  # a resumed sweep must not train again
    sweep.main(argv)
    assert (out / "paper.json").read_text() == "stale"
    assert "| `paper` | 40x4 |" in capsys.readouterr().out
    assert policy.startswith(b"{")
    sweep.main([a if a != "2" else "3" for a in argv])  # another run (3 trials): trained again
    assert (out / "paper.json").read_bytes() == policy
    assert json.loads((out / "paper.eval.json").read_text())["trials"] == 3


def test_sweep_rejects_an_unknown_variant_before_training(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        sweep.main(["--out", str(tmp_path), "nonsense"])
    assert e.value.code == 2
    assert "unknown variant 'nonsense'" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())
