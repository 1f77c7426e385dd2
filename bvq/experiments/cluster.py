"""Runs the experiment's jobs on a Dask cluster (``bvq experiment --scheduler``), checked first.

A cluster run must write the bytes a local run writes. So before a run touches its output folder,
the scheduler must answer, have a worker, and every worker must run this very code: the same bvq
(version and a hash of its source files), Python and numeric libraries, judged by what the
worker loaded, not by the files now on its disk. A worker that joins later is checked at its
first task. The tasks are the same pure ``trials.run`` calls a process pool gets, and their
results come back to this process, which caches them as in a local run: an interrupted cluster
run resumes from the cache, and a killed worker costs only a rerun of its tasks, which the
scheduler gives to another worker.
"""

from __future__ import annotations

import asyncio
import functools
import hashlib
import importlib.metadata
import platform
import re
from contextlib import contextmanager
from pathlib import Path

import bvq
from bvq.errors import BvqError

#: ``[tcp|tls://]HOST:PORT``; HOST a name, an IPv4 address or a bracketed IPv6 one
_ADDRESS = re.compile(r"(?:(tcp|tls)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9][A-Za-z0-9.-]*):(\d{1,5})")
_LIBRARIES = ("numpy", "scipy", "pymunk")  #: what a trial computes with besides bvq and Python


def parse_address(text: str) -> str:
    """The scheduler address as Dask wants it (``tcp://`` when no scheme is given)."""
    m = _ADDRESS.fullmatch(text.strip())
    if m is None or not 1 <= int(m[3]) <= 65535:
        raise BvqError(f"scheduler {text!r}: not an address like tcp://HOST:PORT")
    return f"{m[1] or 'tcp'}://{m[2]}:{int(m[3])}"


def source_hash(root: Path) -> str:
    """SHA-256 over a package's Python files (names and contents): the code a result comes from.
    Package data (templates, the shipped policy) does not enter a trial, so it is left out."""
    h = hashlib.sha256()
    for p in sorted(root.rglob("*.py")):
        h.update(p.relative_to(root).as_posix().encode() + b"\0" + hashlib.sha256(p.read_bytes()).digest())
    return h.hexdigest()[:16]


def fingerprint() -> dict[str, str]:
    """What decides a task's bytes in this process: bvq's version and source, Python, the libraries."""
    return {"bvq": bvq.__version__, "source": source_hash(Path(bvq.__file__).parent),
            "python": platform.python_version(), **{m: importlib.metadata.version(m) for m in _LIBRARIES}}


@functools.cache
def loaded_fingerprint() -> dict[str, str]:
    """This process's fingerprint as of its first call. A worker keeps the modules it imported then,
    so this, not the files now, says what it computes with: a worker left running while bvq
    changed on disk is refused until it is restarted."""
    return fingerprint()


def _mismatch(worker: str, theirs: dict, here: dict) -> str:
    """One line naming the worker and, for both sides, bvq's version and whatever else differs."""
    shown = ["bvq"] + [k for k in here if k != "bvq" and theirs.get(k) != here[k]]
    theirs_s, here_s = (", ".join(f"{k} {fp.get(k, '?')}" for k in shown) for fp in (theirs, here))
    return (f"worker {worker} runs {theirs_s}; this machine runs {here_s}: install the same bvq "
            "on every worker (other code would give other results)")


def run_checked(expected: dict, fn, *args):
    """A cluster task: refuse to compute with code other than the submitter's, then run ``fn``."""
    mine = loaded_fingerprint()
    if mine != expected:
        from distributed import get_worker  # deferred: distributed is an optional extra

        raise BvqError(_mismatch(get_worker().address, mine, expected))
    return fn(*args)


class _Checked:
    """A ``concurrent.futures``-style executor whose every task goes through :func:`run_checked`."""

    def __init__(self, inner, expected: dict):
        self.inner, self.expected = inner, expected

    def submit(self, fn, *args):
        return self.inner.submit(run_checked, self.expected, fn, *args)


async def _identity(address: str, timeout: float) -> dict:
    from distributed.core import rpc  # deferred: distributed is an optional extra

    r = rpc(address, timeout=timeout)
    try:
        return await r.identity()
    finally:
        await r.close_rpc()


def _reach(address: str, timeout: float) -> None:
    """Ask the server at ``address`` who it is, within ``timeout``: Dask's own client would wait for
    ever on a port where something else listens."""
    try:
        who = asyncio.run(asyncio.wait_for(_identity(address, timeout), timeout))
    except (OSError, TimeoutError):
        raise BvqError(f"scheduler {address}: no Dask scheduler answered within {timeout:g} s "
                       "(is `dask scheduler` running there? --scheduler-timeout waits longer)") from None
    except Exception as e:  # something answered, but not in Dask's protocol
        raise BvqError(f"scheduler {address}: the server there is not a Dask scheduler ({type(e).__name__})") from None
    if not isinstance(who, dict) or who.get("type") != "Scheduler":
        kind = who.get("type") if isinstance(who, dict) else None
        raise BvqError(f"scheduler {address}: is a Dask {kind or 'server'}, not the scheduler")


def check_workers(client) -> dict:
    """Every worker's :func:`loaded_fingerprint` must equal this process's :func:`fingerprint`
    (the code a local run would use now); returns the latter."""
    here = fingerprint()
    for worker, theirs in sorted(client.run(loaded_fingerprint, on_error="return").items()):
        if isinstance(theirs, BaseException):
            raise BvqError(f"worker {worker} cannot run bvq ({type(theirs).__name__}: {theirs}): "
                           "install the same bvq on every worker")
        if theirs != here:
            raise BvqError(_mismatch(worker, theirs, here))
    return here


def connect(address: str, timeout: float):
    """A client of the scheduler at ``address`` with at least one worker, all running this code;
    returns ``(client, fingerprint)``. Waits at most ``timeout`` for the scheduler, then as long
    for a first worker."""
    try:
        import distributed  # deferred: an optional extra, and its absence is one clear line
    except ImportError:
        raise BvqError("a cluster run needs the distributed package (bvq's cluster extra): "
                       "pip install distributed") from None
    addr = parse_address(address)
    _reach(addr, timeout)
    try:
        client = distributed.Client(addr, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError):
        raise BvqError(f"scheduler {addr}: stopped answering while connecting") from None
    try:
        try:
            client.wait_for_workers(1, timeout=timeout)
        except TimeoutError:
            raise BvqError(f"scheduler {addr} has no workers (waited {timeout:g} s): "
                           f"start some with `dask worker {addr}`") from None
        return client, check_workers(client)
    except BaseException:
        client.close()
        raise


@contextmanager
def executor(address: str, timeout: float):
    """The checked cluster as a ``concurrent.futures``-style executor; the client closes on exit
    (cancelling what is still queued, as an interrupted local run does)."""
    client, expected = connect(address, timeout)
    try:
        yield _Checked(client.get_executor(), expected)
    finally:
        client.close()
