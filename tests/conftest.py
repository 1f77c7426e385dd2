"""Shared by the whole test tree, which mirrors the package (``tests/<subpackage>/``).

pytest's default ``prepend`` import mode puts this folder on ``sys.path``, so the helpers beside
it (``helpers``, ``toolchain``, ``twin_board``, ``scripts``) import by name from any subfolder.
"""

from __future__ import annotations

import pytest
from click.testing import CliRunner


@pytest.fixture
def runner() -> CliRunner:
    """Runs ``bvq`` in-process, stderr kept apart from stdout (click ≥ 8.2)."""
    return CliRunner()
