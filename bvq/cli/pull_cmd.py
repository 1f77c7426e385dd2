"""``bvq pull``: an online-learning board's live table, over serial, into a policy file."""

from __future__ import annotations

import click

from bvq import atomic
from bvq.hil.pull import pull
from bvq.pipeline import policy as pf
from bvq.pipeline.defaults import resolve_policy
from bvq.telemetry.fields import BOOT_NAMES


@click.command("pull")
@click.option("--port", "-p", required=True, help="serial port of a board running online-learning firmware")
@click.option("--baud", "-b", type=click.IntRange(1, 12_000_000), default=115200, show_default=True)
@click.option("--policy", "policy_path", type=click.Path(dir_okay=False), default=None,
              help="the policy file the firmware was exported from (default: the shipped one)")
@click.option("-o", "--out", "out_path", required=True, type=click.Path(dir_okay=False),
              help="the policy file to write: the board's table as q, everything else --policy's")
@click.option("--pause", is_flag=True, help="hold the learner still while the table is read (then let it go on)")
def command(port, baud, policy_path, out_path, pause) -> None:
    """Read the board's table (TABLE frames, CRC-checked, chunk by chunk) into an ordinary policy file
    that bvq evaluate, verify and export accept: q = the int16 table / 256."""
    from bvq.telemetry.link import Link  # deferred: pyserial, for the one command that opens a port

    path = resolve_policy(policy_path)
    atomic.check_outputs({"-o": out_path}, {"--policy": path})
    policy = pf.load(path)
    link = Link(port, baud)
    try:
        learned, st = pull(link, policy, pause, port)
    finally:
        link.close()
    pf.save(learned, out_path)
    info = learned.training["online"]
    trim = info.get("trim")
    click.echo(f"pull: {st['n_q']} entries after {info['updates']} updates from {port} (its table at boot: "
               f"{BOOT_NAMES.get(st['boot'], '?')}; {st['saves']} saves since"
               f"{'; table frozen' if info.get('table') == 'frozen' else ''}"
               f"{_trim_text(trim)}{_floor_text(info.get('floor'))}); wrote {out_path}")


def _trim_text(trim: dict | None) -> str:
    return f"; wheel trim t = {trim['t']}/1024" if trim else "; no wheel trim"


def _floor_text(floor: dict | None) -> str:
    return f"; Sharp floors {floor['f'][0]} and {floor['f'][1]}" if floor else "; no Sharp floor"
