"""The board's learner: tabular Q-learning in int16 fixed point, defined once in integer Python
(its C twin, ``bvq_learn_*`` in the generated firmware, must match it bit for bit).

**Q format: Q8.8** (int16, value / 256 reward units, -128 .. +127.996). The rewards it learns
from are a few units (goal +10, a contact -20, -0.1 a decision) and a table trained in floats
holds values down to about -12 (the shipped one), so eight integer bits leave headroom, and
eight fraction bits resolve a step reward of 0.1 to 0.4 %. Every sum is taken in int32 and
saturated to int16 once, at the end.

**Reward** of one decision, from what the board itself knows (Q8.8)::

    r = r_step
      + r_contact               if the contact flag (bumper or stall) was set on any tick of it
      + progress                (((d_before - d_after) * prog_k) >> prog_shift): mm gained by
                                 the board's odometry, d = isqrt(squared distance)
      + r_arrive                if the board arrived (its odometric stop); the episode ends

**Update** (``alpha = 2**-alpha_shift``, ``gamma = gamma_q15 / 32768``; ``>>`` is arithmetic,
rounding down, as gcc does on signed ints)::

    target = r + ((gamma_q15 * max_a Q[s2]) >> 15)         no bootstrap when the episode ended
    Q[s][a] = sat16(Q[s][a] + ((target - Q[s][a] + half) >> alpha_shift)),  half = 2**(alpha_shift-1)

**Choice**: xorshift32 (13, 17, 5) steps once per decision; if its top 16 bits are below
``eps_q16`` the action is ``(x & 0xFFFF) % n_actions``, else the row's greedy action (lowest
index on ties, as :func:`bvq.pipeline.reference.argmax`).

**Table off** (``table = 0``, a board that learns only its wheel trim, :mod:`bvq.pipeline.trim`):
every choice is the live table's greedy one, as when paused; nothing is updated and the generator
does not step.

**Start**: the exported int8 table times ``init_k`` (one integer for the whole table; int8
rows are relative to their best action, so every greedy choice is the frozen table's until
the first update), or zeros.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from bvq.errors import BvqError
from bvq.pipeline.actions import round_half_away
from bvq.pipeline.quantize import quantize

Q_ONE = 256  #: 1.0 reward unit in Q8.8
Q_MIN, Q_MAX = -32768, 32767
RNG_SEED = 0x2545F491  #: the generator's state after a reset unless a seed is given (never 0)


def sat16(v: int) -> int:
    return Q_MIN if v < Q_MIN else Q_MAX if v > Q_MAX else v


def to_q(x: float) -> int:
    """Reward units -> Q8.8, rounded half away from zero and saturated."""
    return sat16(round_half_away(x * Q_ONE))


def xorshift32(x: int) -> int:
    """Marsaglia's xorshift32 (13, 17, 5) on a uint32."""
    x ^= (x << 13) & 0xFFFFFFFF
    x ^= x >> 17
    x ^= (x << 5) & 0xFFFFFFFF
    return x


def isqrt32(v: int) -> int:
    """floor(sqrt(v)) of a uint32 (the C does it bit by bit)."""
    return math.isqrt(v)


@dataclass(frozen=True)
class LearnParams:
    """Every integer the board's learner uses (:func:`params` makes them from reward units)."""

    n_states: int
    n_actions: int
    alpha_shift: int  #: alpha = 2**-alpha_shift
    gamma_q15: int  #: gamma * 32768
    eps_q16: int  #: epsilon * 65536
    r_step: int  #: Q8.8, once per decision
    r_contact: int  #: Q8.8, a decision with the contact flag
    r_arrive: int  #: Q8.8, the decision the board arrives
    prog_k: int  #: progress reward per mm = prog_k / 2**prog_shift (Q8.8), 0..255
    prog_shift: int
    init_k: int  #: start table = int8 table * init_k (0: zeros)
    table: int = 1  #: 1: the table learns; 0: it stays as it booted (greedy choices, no updates)


def params(n_states: int, n_actions: int, *, alpha: float = 1 / 16, gamma: float = 0.99, epsilon: float = 0.05,
           step: float = -0.1, contact: float = -20.0, arrive: float = 10.0, progress_per_m: float = 1.0,
           init_k: int = 0, table: bool = True) -> LearnParams:
    """The integers for rewards in reward units (the memory gate's training rewards by default:
    docs/online.md); alpha is rounded to a power of two."""
    if not 0 < alpha <= 1:
        raise BvqError(f"online learning: alpha must be in (0, 1], got {alpha:g}")
    if not 0 <= gamma < 1 or not 0 <= epsilon <= 1:
        raise BvqError("online learning: gamma must be in [0, 1) and epsilon in [0, 1]")
    if not 0 <= progress_per_m <= 10:
        raise BvqError(f"online learning: progress reward must be 0..10 per metre, got {progress_per_m:g}")
    if not 0 <= init_k <= Q_MAX // 127:
        raise BvqError(f"online learning: init_k must be 0..{Q_MAX // 127}, got {init_k}")
    shift = max(0, min(15, round(-math.log2(alpha))))
    per_mm = progress_per_m * Q_ONE / 1000.0
    ps = 15
    while ps > 0 and round_half_away(per_mm * (1 << ps)) > 255:
        ps -= 1
    return LearnParams(n_states, n_actions, shift, min(32767, round_half_away(gamma * 32768)),
                       min(65535, round_half_away(epsilon * 65536)), to_q(step), to_q(contact), to_q(arrive),
                       round_half_away(per_mm * (1 << ps)), ps, init_k, int(bool(table)))


def init_k_for(scales: Sequence[float]) -> int:
    """``init_k`` that maps a typical int8 step back to reward units: 256 / the median row scale
    (rows without spread, scale 1, left out), clamped so that 127 * init_k fits in int16."""
    s = sorted(x for x in scales if x != 1.0 and math.isfinite(x) and x > 0)
    if not s:
        return Q_ONE // 127 or 1
    k = round_half_away(Q_ONE / s[len(s) // 2])
    return max(1, min(Q_MAX // 127, k))


def start_table(p: LearnParams, q8: Sequence[Sequence[int]]) -> list[int]:
    """The live table at boot: flat (state-major), the int8 table scaled, or zeros."""
    return [v * p.init_k for row in q8 for v in row]


def boot(q: Sequence[Sequence[float]], zeros: bool = False, **kw) -> tuple[LearnParams, list[list[int]]]:
    """The parameters a board exported from the float table ``q`` learns with (``kw``: reward
    units, as :func:`params`) and the int8 table it starts from: ``init_k`` maps the median row
    scale back to reward units (0: start from zeros)."""
    qz = quantize(q)
    lp = params(len(q), len(q[0]), init_k=0 if zeros else init_k_for(qz.scales), **kw)
    return lp, qz.q8


def table_rows(n_actions: int, q: Sequence[int]) -> list[list[float]]:
    """The live table in reward units, one row per state (exact: Q8.8 / 256 is a binary fraction),
    as a policy file stores it: its greedy choices are the board's on the int16 table."""
    return [[v / Q_ONE for v in q[i:i + n_actions]] for i in range(0, len(q), n_actions)]


def greedy(p: LearnParams, q: Sequence[int], s: int) -> int:
    base = s * p.n_actions
    best, a = q[base], 0
    for i in range(1, p.n_actions):
        if q[base + i] > best:
            best, a = q[base + i], i
    return a


def row_max(p: LearnParams, q: Sequence[int], s: int) -> int:
    base = s * p.n_actions
    return max(q[base:base + p.n_actions])


def reward(p: LearnParams, contact: bool, d_before: int, d_after: int, arrived: bool) -> int:
    """One decision's reward (int32; the update saturates once)."""
    r = p.r_step
    if contact:
        r += p.r_contact
    r += ((d_before - d_after) * p.prog_k) >> p.prog_shift
    if arrived:
        r += p.r_arrive
    return r


def td_value(qsa: int, best2: int, r: int, terminal: bool, alpha_shift: int, gamma_q15: int) -> int:
    """Q[s][a] after one update, from its value, max_a Q[s2] and the reward (all Q8.8)."""
    target = r if terminal else r + ((gamma_q15 * best2) >> 15)
    return sat16(qsa + ((target - qsa + ((1 << alpha_shift) >> 1)) >> alpha_shift))


def update(p: LearnParams, q: list[int], s: int, a: int, r: int, s2: int, terminal: bool) -> int:
    """The TD update of Q[s][a] in place; returns the new value."""
    i = s * p.n_actions + a
    q[i] = td_value(q[i], row_max(p, q, s2), r, terminal, p.alpha_shift, p.gamma_q15)
    return q[i]


def choose(p: LearnParams, q: Sequence[int], s: int, rng: int) -> tuple[int, int]:
    """``(action, generator state)``: epsilon-greedy on row ``s``."""
    rng = xorshift32(rng)
    return pick(p, q, s, rng), rng


def pick(p: LearnParams, q: Sequence[int], s: int, x: int) -> int:
    """The choice for the generator's new state ``x``: explore when its top half is below
    ``eps_q16``, else row ``s``'s greedy action."""
    if (x >> 16) < p.eps_q16:
        return (x & 0xFFFF) % p.n_actions
    return greedy(p, q, s)


@dataclass
class Learning:
    """The learner's state on the board between decisions."""

    q: list[int]  #: the live table, flat
    rng: int = RNG_SEED
    s: int = -1  #: the state of the decision under way (-1: none yet this episode)
    a: int = 0
    d: int = 0  #: the goal's distance (mm) when it began
    contact: bool = False  #: the contact flag was seen during it
    updates: int = 0  #: uint32, wraps
    paused: bool = False  #: paused: greedy choices, no updates (as a board whose table does not learn)
    r: int = 0  #: the reward :meth:`prepare` left for :meth:`finish`

    def begin(self) -> None:
        """A new episode (``bvq_reset``): no decision under way; the table and generator stay."""
        self.s, self.contact = -1, False

    def see(self, flags: int) -> None:
        """Every tick: latch the contact flag (bit 0) for the decision under way."""
        if flags & 1:
            self.contact = True

    def decide(self, p: LearnParams, s2: int, d: int, arrived: bool) -> int:
        """At a decision boundary in state ``s2`` with the goal ``d`` mm away: update the decision
        that ends here (unless paused or none), then choose the next one."""
        self.prepare(p, d, arrived)
        return self.finish(p, s2, arrived)

    def prepare(self, p: LearnParams, d: int, arrived: bool) -> None:
        """The half of :meth:`decide` that needs no state, which the board runs while its second
        ADC conversion runs: the reward of the decision that ends, and the generator's step."""
        learns = p.table and not self.paused
        if self.s >= 0 and learns:
            self.r = reward(p, self.contact, self.d, d, arrived)
        if learns:
            self.rng = xorshift32(self.rng)
        self.d, self.contact = d, False

    def finish(self, p: LearnParams, s2: int, arrived: bool) -> int:
        """The other half, in state ``s2``: the update with the prepared reward, and the choice."""
        learns = p.table and not self.paused
        if self.s >= 0 and learns:
            update(p, self.q, self.s, self.a, self.r, s2, arrived)
            self.updates = (self.updates + 1) & 0xFFFFFFFF
        a = pick(p, self.q, s2, self.rng) if learns else greedy(p, self.q, s2)
        self.s, self.a = (-1 if arrived else s2), a
        return a
