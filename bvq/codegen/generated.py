"""``generated/``: the export of the shipped default policy for every target, kept in git.

Rerun after the default policy changes::

    python -m bvq.codegen.generated            # uses bvq/data/default_policy.json
    python -m bvq.codegen.generated POLICY.json

``tests/codegen/test_generated.py`` regenerates in memory and compares byte for byte.
"""

from __future__ import annotations

import sys
from pathlib import Path

from bvq.pipeline.defaults import resolve_policy
from bvq.boards import get_board, names
from bvq.codegen.export import MARKER, ExportOptions, render_files, write_tree
from bvq.errors import BvqError
from bvq.pipeline import policy as pf
from bvq.robot import robot_for

GENERATED = Path(__file__).resolve().parents[2] / "generated"


def _files(policy: pf.Policy, target: str) -> dict[str, str]:
    """One board's export with the policy's robot on that board (its default pins)."""
    board = get_board(target)
    robot = robot_for(policy, None, "policy", board=target if board.ticks else None)
    files, _ = render_files(policy, target, ExportOptions(robot=robot))
    return files


def expected_files(policy: pf.Policy) -> dict[str, str]:
    """{path under generated/: text} for every board, default options."""
    out = {}
    for target in names():
        out.update({f"{target}/{k}": v for k, v in _files(policy, target).items()})
    return out


def regenerate_generated(policy_path: str | Path | None = None, root: str | Path = GENERATED) -> list[Path]:
    """Write ``root/<board>/`` for every board from the policy; returns the folders written."""
    policy = pf.load(resolve_policy(str(policy_path) if policy_path else None))
    root = Path(root)
    done = []
    for target in names():
        done.append(write_tree(root / target, _files(policy, target), force=True))
    return done


def differences(policy: pf.Policy, root: str | Path = GENERATED) -> list[str]:
    """Paths that differ between ``root`` and a fresh render (missing, changed or extra)."""
    root = Path(root)
    want = expected_files(policy)
    have = {str(p.relative_to(root)): p for t in names() if (root / t).is_dir()
            for p in (root / t).rglob("*") if p.is_file() and p.name != MARKER}
    diff = [k for k in want if k not in have or have[k].read_bytes() != want[k].encode()]
    return sorted(diff + [k for k in have if k not in want])


if __name__ == "__main__":
    args = sys.argv[1:]
    if len(args) > 1 or args and args[0] in ("-h", "--help"):
        print(__doc__.strip())
        sys.exit(0 if args[0] in ("-h", "--help") else 2)
    try:
        for d in regenerate_generated(resolve_policy(args[0]) if args else None):
            print(f"wrote {d}")
    except BvqError as e:
        sys.exit(f"bvq: error: {e}")
