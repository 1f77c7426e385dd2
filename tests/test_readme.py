"""The README's two set-up commands stay true: CI runs exactly the README's test command."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _readme_commands():
    return re.findall(r"```sh\n(.+?)\n```", (ROOT / "README.md").read_text())


def test_readme_opens_with_two_setup_commands():
    cmds = _readme_commands()
    assert len(cmds) >= 2
    main, tests = cmds[0], cmds[1]
    assert main.startswith("pip install") and "bvq train" in main
    assert tests.startswith("pip install") and "pytest" in tests


def test_ci_runs_the_readme_test_command():
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert _readme_commands()[1] in ci


def test_readme_main_job_trains_exports_and_measures(tmp_path):
    """The README's first command, run as written (the fit shortened: 3 episodes, 2 seeds, 2 layouts a block)."""
    import shlex
    import subprocess

    main = _readme_commands()[0]
    steps = [s.strip() for s in main.split("&&")]
    assert steps[0] == "pip install -e ."
    names = [shlex.split(s)[1] for s in steps[1:]]
    assert names == ["train", "export", "verify-footprint"]
    for s in steps[1:]:
        argv = shlex.split(s)
        if argv[1] == "train":
            argv += ["--episodes", "3", "--seeds", "2", "--tune-trials", "2", "--select-trials", "2",
                     "--test-trials", "2"]
        r = subprocess.run(argv, cwd=tmp_path, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, f"{s}: {r.stderr[-500:]}"
    assert (tmp_path / "policy.json").is_file()
    assert (tmp_path / "firmware" / "bvq_robot" / "bvq_robot.ino").is_file()
    assert "controller:" in r.stdout and "of the 1024 B budget" in r.stdout
