"""Context for the portable C core (``bvq_policy.h.j2`` / ``bvq_policy.c.j2``).

Turns one :class:`~bvq.pipeline.spec.Pipeline` plus an int8 Q-table into the macros and
tables the templates print. Every number here is the one the Python reference uses.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

from bvq.codegen import cemit
from bvq.errors import BvqError
from bvq.pipeline import deadreckon
from bvq.pipeline.quantize import Quantized
from bvq.pipeline.spec import Pipeline

#: ADC codes this close to either rail are a wiring fault: a Sharp output spans ~0.3-3.2 V.
RAIL_SHIFT = 7
#: ticks in a row at a rail before the motors stop (a real reading never sits there).
FAULT_TICKS = 3


@dataclass(frozen=True)
class CoreOptions:
    track_mm: int = deadreckon.TRACK_MM
    vmax_mm_s: int = deadreckon.VMAX_MM_S
    goal_heading: int = 0  #: binary angle of the goal direction at reset


def dr_gain(p: Pipeline, opts: CoreOptions) -> int:
    return deadreckon.gain_q8(p.target, opts.vmax_mm_s, opts.track_mm)


def core_context(p: Pipeline, qz: Quantized, policy_sha: str, variant: str, opts: CoreOptions) -> dict[str, Any]:
    t = p.target
    if p.n_states > 65535 or p.n_actions > 255:
        raise BvqError(f"{p.n_states} states x {p.n_actions} actions is too large for the C core")
    worst = max(a - b for a, b in zip(p.lut, p.lut[1:])) * ((1 << p.lut_shift) - 1)
    if worst > 0xFFFF:
        raise BvqError("LUT steps too steep for 16-bit interpolation")
    features = []
    for k, f in enumerate(p.encoder.features):
        features.append(
            {
                "k": k,
                "kind": f.kind,
                "size": f.size,
                "edges": list(f.edges),
                "bits": f.sectors.bit_length() - 1 if f.kind == "bearing" else 0,
            }
        )
    # each row records how to read it back: q ~= q8 / scale + offset (per-state quantization)
    labels = [f"{state_label(p, s)}: /{sc:.4g} {off:+.4g}" for s, (sc, off) in enumerate(zip(qz.scales, qz.offsets))]
    rail = t.adc_max >> RAIL_SHIFT
    return {
        "target": t,
        "variant": variant,
        "policy_sha": policy_sha,
        "encoder": p.encoder,
        "actions": p.actions,
        "quant_rule": qz.rule,
        "agreement": f"{100 * qz.agreement:.1f}",
        "changed": list(qz.changed),
        "features": features,
        "reflex": bool(p.reflex_gain_q8),
        "reflex_gain_q8": p.reflex_gain_q8,
        "reflex_mul": reflex_mul(p),
        "reflex_range_mm": p.reflex_range_mm,
        "lut_shift": p.lut_shift,
        "rail": rail,
        "fault_ticks": FAULT_TICKS,
        "dr_gain_q8": dr_gain(p, opts),
        "goal_heading": opts.goal_heading,
        "lut_table": cemit.c_table("uint16_t", "bvq_lut", p.lut, per_line=8),
        "q_table": cemit.c_table2("int8_t", "bvq_q", qz.q8, labels=labels),
        "duty_table": cemit.c_table2(
            "int16_t", "bvq_duties", p.duties, labels=[a.name for a in p.actions.actions]
        ),
        "action_names": [a.name for a in p.actions.actions],
        "define": cemit.c_define,
        "comment": cemit.c_comment,
        "state_bytes": None,
    }


def reflex_mul(p: Pipeline) -> str:
    """The cheapest C product that is exact for every proximity 0..range_mm."""
    g, top = p.reflex_gain_q8, p.reflex_range_mm
    if 0 <= g and g * top <= 0xFFFF:
        return "u16"
    if 0 <= g <= 0xFFFF:
        return "u32"
    return "s32"


def state_label(p: Pipeline, s: int) -> str:
    """Human label of a state index, most significant feature first: ``d2 b7`` etc."""
    digits = []
    for f in reversed(p.encoder.features):
        digits.append((f.kind, s % f.size))
        s //= f.size
    short = {"dmin": "d", "dleft": "dl", "dright": "dr", "bearing": "b", "contact": "c", "side": "s"}
    return " ".join(f"{short[k]}{v}" for k, v in reversed(digits))


def q8_rows(qz: Quantized) -> Sequence[Sequence[int]]:
    return qz.q8
