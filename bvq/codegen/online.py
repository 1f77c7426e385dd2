"""What ``bvq export --online-learning`` adds to an export: the learner's C (``bvq_learn.h/.c``,
:mod:`bvq.codegen.learn`), which the core's tick runs (``stages/bvq_online.h.j2``), and its options."""

from __future__ import annotations

from dataclasses import dataclass

from bvq.boards import Board
from bvq.codegen import render
from bvq.codegen.learn import render_learn
from bvq.errors import BvqError
from bvq.pipeline import learner as fx
from bvq.pipeline import policy as pf
from bvq.pipeline import sensor_floor as sf
from bvq.pipeline import tick as tk
from bvq.pipeline import trim as wt
from bvq.robot import RobotProfile
from bvq.robot.profile import trim_params

#: updates between saves by default: 18,000 updates an hour of driving (5 decisions a second)
#: give 72 saves an hour, each slot cell rewritten at most every other save (docs/online.md)
SAVE_EVERY = 250


@dataclass(frozen=True)
class OnlineOptions:
    """How the board learns and keeps its table."""

    zeros: bool = False  #: start from a zero table instead of the int8 table times init_k
    save_every: int = SAVE_EVERY  #: updates between saves of the table (and a save at each arrival)
    trim: bool = True  #: learn the wheel trim too (on a robot with encoders; --no-trim: not)
    table: bool = True  #: the table learns (--frozen-table: only the trim and the floor do)
    floor: bool = True  #: learn the Sharp floor too (--no-floor: not)
    trim_params: wt.TrimParams | None = None  #: the trim's constants (None: the robot's), for checks

    def __post_init__(self) -> None:
        if not 1 <= self.save_every <= 65535:
            raise BvqError(f"--save-every must be 1..65535 updates, got {self.save_every}")
        if not self.table and not self.trim and not self.floor:
            raise BvqError("--frozen-table with --no-trim and --no-floor: the board would learn nothing (export "
                           "without --online-learning for a frozen board)")


def learn_params(policy: pf.Policy, opts: OnlineOptions) -> fx.LearnParams:
    """The learner the board runs: the default rewards, ``init_k`` from the policy's int8 table."""
    return fx.boot(policy.q, opts.zeros, table=opts.table)[0]


#: what the C's widths hold of a TrimParams: t is int16 and 1024 - limit must stay positive; a
#: leaky sum of 2**leak windows of at most 4095 must fit its uint16 (leak 5 could wrap it)
TRIM_LIMITS = {"count_shift": (0, 15), "duty_shift": (0, 15), "leak": (0, 4), "step": (1, 1023),
               "limit": (0, 1023)}


SCALE_MAX = 32767 * 256 - 512  #: |duty x trim| the C's scale holds (stages/bvq_trim.h, BVQ_TRIM_SCALE)


def trim_for(policy: pf.Policy, opts: OnlineOptions, robot: RobotProfile, pwm_max: int) -> wt.TrimParams | None:
    """The wheel trim the board learns, or None (--no-trim, or a robot without encoders); a
    frozen table with no trim to learn is refused."""
    tp = None
    if opts.trim:
        tp = opts.trim_params or trim_params(robot, pwm_max, policy.decision_ticks)
    if tp is None and not opts.table and not opts.floor:
        raise BvqError(f"--frozen-table --no-floor: robot {robot.name} has no encoders, so it has no wheel trim "
                       "to learn and the board would learn nothing")
    for name, (lo, hi) in TRIM_LIMITS.items():
        v = getattr(tp, name, lo)
        if not lo <= v <= hi:
            raise BvqError(f"wheel trim: {name} must be {lo}..{hi} for the C, got {v}")
    if tp is not None and pwm_max * tp.limit > SCALE_MAX:
        raise BvqError(f"wheel trim: a duty of {pwm_max} times the limit {tp.limit} is over the C scale's "
                       f"{SCALE_MAX} (its (512 - d k) >> 8 is an int16)")
    return tp


def floor_for(opts: OnlineOptions, target, rail: int | None = None) -> sf.FloorParams | None:
    """The Sharp floor the board learns on ``target``'s ADC, or None (--no-floor); its rail must
    be the guard's (``rail``: the core's BVQ_RAIL, checked when given)."""
    if not opts.floor:
        return None
    fp = tk.floor_params(target)
    if rail is not None and fp.rail != rail:
        raise BvqError(f"Sharp floor: its rail {fp.rail} is not the guard's {rail} (codes)")
    return fp


def online_twin(policy: pf.Policy, opts: OnlineOptions, q8, robot: RobotProfile, target) -> tk.Online:
    """The Python twin of the board's learning stage at boot (table, generator, wheel trim, floor)."""
    return tk.Online.start(learn_params(policy, opts), q8, trim_for(policy, opts, robot, target.pwm_max),
                           floor_for(opts, target))


def online_summary(policy: pf.Policy, opts: OnlineOptions, robot: RobotProfile, pwm_max: int) -> str:
    """The line ``bvq export --online-learning`` prints: what the board learns, where its table
    starts, when it is saved, so a user sees what the options (and the robot) left on."""
    lp = learn_params(policy, opts)
    tp = trim_for(policy, opts, robot, pwm_max)
    start = "zeros" if lp.init_k == 0 else f"the int8 table x {lp.init_k}"
    table = (f"the table in RAM starts as {start}, frozen (--frozen-table)" if not opts.table else
             f"the table in RAM starts as {start}, saved every {opts.save_every} updates and at each arrival")
    trim = ("a wheel trim from the encoders (not saved: re-learnt after each boot)" if tp is not None else
            "no wheel trim (--no-trim)" if not opts.trim else
            f"no wheel trim (robot {robot.name} has no encoders)")
    floor = ("each Sharp's floor (not saved: re-learnt after each boot)" if opts.floor else
             "no Sharp floor (--no-floor)")
    return f"online learning: {table}; {trim}; {floor}"


def learn_files(policy: pf.Policy, opts: OnlineOptions) -> dict[str, str]:
    """``bvq_learn.h`` and ``bvq_learn.c``, reading the start table from the core's ``bvq_q``."""
    return render_learn(learn_params(policy, opts), q8_in_flash=True)


SLOT_HEAD = 12  #: a slot's bytes before the table (commit, version, policy, n_q, seq: bvq_persist.h)


def persist_context(board: Board, p: fx.LearnParams, opts: OnlineOptions) -> dict:
    """The store's layout for ``board``: two slots of the header, the table and a CRC; refused
    when the board keeps nothing or they do not fit."""
    nv = board.nv
    if nv is None:
        raise BvqError(f"{board.name}: keeps no table over a power cut, so it cannot learn online")
    slot = SLOT_HEAD + 2 * p.n_states * p.n_actions + 2
    stride = nv.stride or slot
    if slot > stride or stride + slot > nv.size:
        raise BvqError(f"{board.name}: two slots of {slot} B (the table's {p.n_states} x {p.n_actions} entries) "
                       f"do not fit its {nv.size} B of {nv.what}")
    return {"nv": nv, "slot_bytes": slot, "nv_stride": stride, "nv_addr": nv.addr, "save_every": opts.save_every}


def persist_files(board: Board, policy: pf.Policy, opts: OnlineOptions, here: str, ctx: dict) -> dict[str, str]:
    """``bvq_persist.h/.c`` (slots, boot, when to save) and the board's ``bvq_nv.c`` (its store)."""
    ctx = {**ctx, **persist_context(board, learn_params(policy, opts), opts)}
    out = {here + n: render.render(n + ".j2", ctx) for n in ("bvq_persist.h", "bvq_persist.c")}
    out[here + "bvq_nv.c"] = render.render(board.nv.template, ctx)
    return out
