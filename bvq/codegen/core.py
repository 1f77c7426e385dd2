"""Context for the portable C core (``bvq_policy.h.j2`` / ``bvq_policy.c.j2``).

Turns one :class:`~bvq.pipeline.spec.Pipeline` plus an int8 Q-table into the macros and
tables the templates print. Every number here is the one the Python reference uses.
"""

from __future__ import annotations

from typing import Any, Sequence

from bvq.codegen import cemit
from bvq.errors import BvqError
from bvq.pipeline import reference, trig
from bvq.pipeline.actions import round_half_away
from bvq.pipeline.features import KINDS, c_digit
from bvq.pipeline.quantize import Quantized
from bvq.pipeline.spec import Pipeline
from bvq.pipeline.tick import FAULT_TICKS, RAIL_SHIFT
from bvq.robot import DEFAULT as DEFAULT_ROBOT
from bvq.robot import RobotProfile
from bvq.robot.profile import odo_params


def core_context(p: Pipeline, qz: Quantized, policy_sha: str, variant: str,
                 robot: RobotProfile = DEFAULT_ROBOT, lut_every: int = 0) -> dict[str, Any]:
    """Everything the core's templates print, for one pipeline, table and robot; ``lut_every``:
    the LUTs as anchors every so many knots and byte steps (:func:`lut_context`; 0: plain)."""
    t = p.target
    if p.n_states > 65535 or p.n_actions > 255:
        raise BvqError(f"{p.n_states} states x {p.n_actions} actions is too large for the C core")
    chunks, q_src = row_reads(p.n_actions, quads=not p.reflex_gain_q8 or p.n_actions <= 4)
    features = []
    for k, f in enumerate(p.encoder.features):
        kind = KINDS[f.kind]
        features.append({"k": k, "kind": f.kind, "size": f.size, "edges": list(f.edges),
                         "bits": f.sectors.bit_length() - 1 if f.is_bearing else 0,
                         "bins": kind.c_bins, "reads": kind.reads, "c_digit": c_digit(f.kind, k)})
    # each row records how to read it back: q ~= q8 / scale + offset (per-state quantization)
    labels = [f"{state_label(p, s)}: /{sc:.4g} {off:+.4g}" for s, (sc, off) in enumerate(zip(qz.scales, qz.offsets))]
    rail = t.adc_max >> RAIL_SHIFT
    return {**robot_context(robot, t.pwm_max), **stage_context(p), **lut_context(p, lut_every), **reflex_context(p),
        "target": t,
        "variant": variant,
        "policy_sha": policy_sha,
        "encoder": p.encoder,
        "actions": p.actions,
        "quant_rule": qz.rule,
        "agreement": f"{100 * qz.agreement:.1f}",
        "changed": list(qz.changed),
        "features": features,
        "decision_ticks": p.decision_ticks,
        "state_type": "uint8_t" if p.n_states <= 256 else "uint16_t",
        "row_chunks": chunks,
        "q_src": q_src,
        "rail": rail,
        "fault_ticks": FAULT_TICKS,
        "q_table": cemit.c_table2("int8_t", "bvq_q", qz.q8, labels=labels),
        "duty_same": p.duties[0] if len(set(p.duties)) == 1 else None,
        "duty_table": cemit.c_table2(
            "int16_t", "bvq_duties", p.duties, labels=[a.name for a in p.actions.actions]
        ),
        "action_names": [a.name for a in p.actions.actions],
        "define": cemit.c_define,
        "state_bytes": None,
    }


def lut_context(p: Pipeline, every: int = 0) -> dict[str, Any]:
    """The LUT and how ``bvq_mm`` interpolates it: one 8 x 8 -> 16 bit product when every step
    fits a byte and the fraction has at most 8 bits, else a 16-bit product; the right sensor's
    own LUT (``bvq_lut_r``, read by ``bvq_mm_r``) when its unit has one. ``every`` > 0 (where the
    steps fit bytes; a power of 2): each table as its anchors (``bvq_lut``, every ``every``-th
    knot) and its steps (``bvq_lut_d``, bytes), a knot read as its anchor less the steps
    between: 35-50 % fewer bytes for up to ``every`` - 1 subtractions a read (an online board's
    choice, ``Board.online_lut_every``, where the bytes are short and the time is not)."""
    steps = [a - b for lut in p.luts for a, b in zip(lut, lut[1:])]
    step = max(steps)
    if min(steps) < 0:
        raise BvqError("the LUT rises somewhere: the C interpolation needs it non-increasing")
    # and the knot's byte offset 2 * (adc >> shift) fits a byte (65 knots: at most 128)
    step8 = step <= 0xFF and 1 <= p.lut_shift <= 8 and p.target.adc_max >> (p.lut_shift - 1) <= 0xFF
    if not step8 and step * ((1 << p.lut_shift) - 1) > 0xFFFF:
        raise BvqError("LUT steps too steep for 16-bit interpolation")
    if every & (every - 1):
        raise BvqError(f"a compact LUT keeps every 2^k-th knot, not every {every}th (Board.online_lut_every)")
    every = every if step8 else 0
    spans = [lut_span(p, False)] + ([lut_span(p, True)] if p.lut_right else [])
    names = ["bvq_lut", "bvq_lut_r"][:len(spans)]
    tables = [lut_tables(name, span["knots"], every) for name, span in zip(names, spans)]
    return {"lut_shift": p.lut_shift, "lut_step_max": step, "lut_step8": step8, "lut_compact": bool(every),
            "lut_every": every, "lut_table": tables[0], "lut_right": bool(p.lut_right),
            "lut_right_table": tables[1] if p.lut_right else "",
            "lut_sides": [("bvq_mm", "bvq_lut", spans[0])] + ([("bvq_mm_r", "bvq_lut_r", spans[1])] if p.lut_right else [])}


def lut_tables(name: str, knots: Sequence[int], every: int) -> str:
    """One sensor's LUT as C: its knots, or (``every`` > 0) its anchors and byte steps."""
    if not every:
        return cemit.c_table("uint16_t", name, knots, per_line=8)
    steps = [a - b for a, b in zip(knots, knots[1:])]
    return (cemit.c_table("uint16_t", name, knots[::every], per_line=8) + "\n"
            + cemit.c_table("uint8_t", name + "_d", steps, per_line=10))


def lut_span(p: Pipeline, right: bool) -> dict[str, Any]:
    """The knots ``bvq_mm`` keeps in flash: from the last of the leading equal ones (``head``) to
    one past the first of the trailing equal ones (``tail``), with the codes clamped to
    ``lo``..``hi`` first. A code whose knot lies before ``head`` interpolates between two equal
    knots, as ``lo`` (knot ``head``, no fraction) does; one at or past knot ``tail`` likewise
    reads what ``hi`` reads; past full scale the clamp is the guard it always was. The Sharp's
    far and near plateaus are a third of the Mega's LUT. ``right``: the right sensor's own LUT."""
    lut = p.luts[1] if right else p.lut
    head = max(i for i in range(len(lut)) if lut[i] == lut[0])
    tail = min(i for i in range(len(lut)) if lut[i] == lut[-1])
    head = min(head, tail - 1)  # a flat LUT keeps its first two knots
    return {"head": head, "tail": tail, "knots": list(lut[head:min(tail + 1, len(lut) - 1) + 1]),
            "lo": head << p.lut_shift, "hi": min(tail << p.lut_shift, p.target.adc_max)}


def reflex_context(p: Pipeline) -> dict[str, Any]:
    """The reflex's gain, range and the width of its product."""
    mul = reflex_mul(p)
    lower_only = mul in ("u8", "u8x2") and turned_within(p)  # the byte products' bvq_less
    prox_max = max(0, p.reflex_range_mm - min(p.lut))  # mm never reads below the LUT's least
    return {
        "reflex": bool(p.reflex_gain_q8),
        "reflex_gain_q8": p.reflex_gain_q8,
        "reflex_mul": mul,
        "reflex_range_mm": p.reflex_range_mm,
        "reflex_prox_max": prox_max,
        # a byte-wide proximity only with the 8-bit product: in the others a
        # uint8_t would promote to (16-bit, signed) int and gain * prox overflow
        "reflex_prox8": mul == "u8" and prox_max <= 0xFF,
        "cut_type": {"u32": "uint32_t", "s32": "int32_t"}.get(mul, "uint16_t"),
        "reflex_clamp_free": lower_only and clamp_free(p),
        "reflex_lower_only": lower_only,
    }


def clamp_free(p: Pipeline) -> bool:
    """True when no duty can reach the lower clamp: every action's least duty, turned by its
    largest goal bias, less the largest cut (at the LUT's nearest mm) stays >= -pwm_max."""
    cut = reference.cut(p, min(min(lut) for lut in p.luts))
    turn = largest_turns(p)
    return all(min(lr) - turn[a] - cut >= -p.target.pwm_max for a, lr in enumerate(p.duties))


def stage_context(p: Pipeline) -> dict[str, Any]:
    """The goal bias's gains and the memory's threshold, when the pipeline has them."""
    mem = p.memory
    return {
        "goal": bool(p.goal_q),
        "goal_shift": p.goal_shift,
        "goal_table": cemit.c_table("uint8_t", "bvq_goal_k", p.goal_q, per_line=8) if p.goal_q else "",
        "memory": mem,
        "memory_near_adc": near_code(p, mem.near_mm) if mem else 0,
        "memory_near_adc_right": near_code(p, mem.near_mm, True) if mem else 0,
    }


def keeps_goal_w(p: Pipeline, online: bool) -> bool:
    """True when bvq_decide stores the goal bias's w in the decision (``goal_w``): a frozen board
    that holds an action recomputes the held one's duty in bvq_settle, which then reuses it."""
    return bool(p.goal_q) and p.decision_ticks > 1 and not online


def near_code(p: Pipeline, near_mm: int, right: bool = False) -> int:
    """The least ADC code that reads nearer than ``near_mm`` (in the right sensor's LUT with
    ``right``): the C's one compare is the reference's ``adc_to_mm(code) < near_mm`` for every
    code (checked here; the LUT falls)."""
    codes = range(p.target.adc_max + 1)
    near = [reference.adc_to_mm(p, c, right) < near_mm for c in codes]
    first = near.index(True) if True in near else p.target.adc_max + 1
    if any(n != (c >= first) for c, n in zip(codes, near)):
        raise BvqError(f"the LUT is not monotonic around {near_mm} mm: the memory's threshold is not one code")
    return first


def robot_context(robot: RobotProfile, pwm_max: int) -> dict[str, Any]:
    """The odometry constants, the goal and the trig tables the core prints for a robot."""
    e = robot.encoders
    return {
        "robot_name": robot.name,
        "robot_sha": robot.geometry_sha,
        "encoders_doc": (f"{e.kind} encoders, {e.counts_per_rev:g} counts/rev" if robot.has_encoders
                         else "no encoders: open-loop odometry"),
        "odo": (odo := odo_params(robot, pwm_max)),
        "wheel_dir": odo.wheel_k,  #: a single-channel encoder's direction lag (0: none)
        "robot_tau_s": robot.drive.motor_tau_s,
        "odo_units": ("each wheel's encoder counts since the last tick" if robot.has_encoders
                      else "the duties driven in the last tick (no encoders)"),
        "goal_x": round_half_away(robot.goal.x_mm),
        "goal_y": round_half_away(robot.goal.y_mm),
        "sin_table": cemit.c_table("int16_t", "bvq_sin_t", trig.SIN_Q14, per_line=8),
        "atan_table": atan_tables(),
    }


def row_reads(n_actions: int, quads: bool = True) -> tuple[list[dict], list[dict]]:
    """How the C reads one Q row: words of 4 (if ``quads``), then 2, then 1 byte, and where
    each action sits. A 4-byte word needs four adjacent free AVR registers; the reflex's two
    cuts live across the argmax, and then a row longer than 4 leaves none (gcc pushes four
    call-saved ones): 2-byte words are 13 cycles faster there.

    >>> chunks, src = row_reads(6)
    >>> [(c["k"], c["off"], c["n"]) for c in chunks]
    [(0, 0, 4), (1, 4, 2)]
    >>> [(s["k"], s["shift"]) for s in src]
    [(0, 0), (0, 8), (0, 16), (0, 24), (1, 0), (1, 8)]
    >>> [(c["off"], c["n"]) for c in row_reads(5, quads=False)[0]]
    [(0, 2), (2, 2), (4, 1)]
    """
    chunks: list[dict] = []
    src: list[dict] = []
    off = 0
    for n in (4, 2, 1) if quads else (2, 1):
        while n_actions - off >= n:
            k = len(chunks)
            chunks.append({"k": k, "off": off, "n": n})
            src += [{"k": k, "shift": 8 * j} for j in range(n)]
            off += n
    return chunks, src


def largest_turns(p: Pipeline) -> list[int]:
    """Each action's largest goal-bias turn, duty counts (both readings past the range, so the
    weight at its most, and the goal 90 degrees off)."""
    return [abs(reference.goal_turn(p, a, 0xFFFF, 0xFFFF, 16384)) for a in range(p.n_actions)]


def turned_within(p: Pipeline) -> bool:
    """Every action's duty, turned by its largest goal bias, stays within +-pwm_max (and 2 *
    pwm_max is a 16-bit int): then a cut (>= 0) can only reach the lower clamp."""
    pwm = p.target.pwm_max
    turn = largest_turns(p)
    return pwm <= 0x3FFF and all(abs(d) + turn[a] <= pwm for a, lr in enumerate(p.duties) for d in lr)


def reflex_mul(p: Pipeline) -> str:
    """The cheapest C product that is exact for every proximity 0..range_mm.

    ``u8``: gain < 256 takes 8 x 8 bit products; ``u8x2``: the gain in two bytes, on a CPU whose
    multiply is 8 x 8, where ``u16``'s 16-bit product does not fit and ``u32`` would take a
    32-bit one. Both keep ``duty - cut`` in 16 bits: either only the lower clamp can bite
    (:func:`turned_within`), or the largest cut plus the largest turned duty fits an int16 and
    ``bvq_less`` clamps both ways.

    >>> from bvq.boards import target_of
    >>> from bvq.pipeline.actions import Reflex
    >>> from bvq.pipeline.spec import build_pipeline
    >>> [reflex_mul(build_pipeline("wide", "veer", Reflex(g, r), target=target_of(t)))
    ...  for g, r, t in [(3.0, 600, "arduino-mega"), (4.0, 250, "arduino-mega"),
    ...                  (3.0, 600, "stm32f103"), (-1.0, 300, "arduino-mega"), (6.0, 300, "arduino-mega")]]
    ['u8', 'u16', 'u32', 's32', 'u8x2']
    """
    g, top = p.reflex_gain_q8, p.reflex_range_mm
    pwm = p.target.pwm_max
    turn = max(largest_turns(p))
    small = turned_within(p) or (max(g, 0) * top >> 8) + pwm + turn <= 0x7FFF  # duty - cut fits an int16
    if 0 <= g <= 0xFF and small:
        return "u8"
    if 0 <= g and g * top <= 0xFFFF:
        return "u16"
    if 0 <= g <= 0xFFFF and small and p.target.mul_bits == 8:
        return "u8x2"
    if 0 <= g <= 0xFFFF:
        return "u32"
    if abs(g) * top <= 0x7FFFFFFF:  # the policy file's gain and range limits keep it so
        return "s32"
    raise BvqError(f"reflex gain_q8 {g} over {top} mm overflows the C core's 32-bit product")


#: one 16-bit anchor of the arctangent table every this many knots; the knots between are byte steps
ATAN_EVERY = 4


def atan_tables() -> str:
    """The arctangent table as ``bvq_octant`` reads it: every 4th knot of ``trig.ATAN_BAM`` in 16
    bits (``bvq_atan_a``) and every step between two knots in a byte (``bvq_atan_d``; the largest
    is 163): 98 B instead of 130, and the interpolation's product 8 x 8 bits."""
    a = trig.ATAN_BAM
    steps = [y - x for x, y in zip(a, a[1:])]
    if not all(0 <= d <= 0xFF for d in steps) or (len(a) - 1) % ATAN_EVERY:
        raise BvqError("the arctangent table's steps do not fit bytes")
    return (cemit.c_table("uint16_t", "bvq_atan_a", a[::ATAN_EVERY], per_line=8) + "\n"
            + cemit.c_table("uint8_t", "bvq_atan_d", steps, per_line=8))


def state_label(p: Pipeline, s: int) -> str:
    """Human label of a state index, most significant feature first: ``d2 b7`` etc."""
    digits = []
    for f in reversed(p.encoder.features):
        digits.append((f.kind, s % f.size))
        s //= f.size
    return " ".join(f"{KINDS[k].short}{v}" for k, v in reversed(digits))


def q8_rows(qz: Quantized) -> Sequence[Sequence[int]]:
    return qz.q8
