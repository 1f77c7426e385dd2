"""Named training set-ups ("variants"): the paper's literal one and what makes learning work.

A variant fixes the decision pipeline (state encoder, action set, optional BV reflex: all
names from :mod:`bvq.pipeline`, so the firmware is generated from the same data), the
learning parameters that differ from the paper's (:class:`bvq.learn.qlearn.TrainConfig`),
simulator overrides that apply *during training only* (evaluation always runs the scenario's
own world) and an optional curriculum over maze densities. ``docs/training.md`` reports every
variant's measured numbers and the command that produced them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from bvq.boards import DEFAULT_BOARD, target_of
from bvq.errors import BvqError
from bvq.learn.qlearn import TrainConfig
from bvq.pipeline.actions import BV_REFLEX, Reflex, gate_name
from bvq.pipeline.spec import Pipeline, build_pipeline
from bvq.sim.config import apply_overrides

#: int8 table plus LUT and tables must stay under 1 kB: the table itself gets at most this.
MAX_TABLE_BYTES = 800


@dataclass(frozen=True)
class Variant:
    name: str
    doc: str
    encoder: str = "paper"
    actions: str = "paper"
    reflex: Reflex | None = None
    train: dict[str, Any] = field(default_factory=dict)  #: TrainConfig fields that differ
    sim: dict[str, Any] = field(default_factory=dict)  #: SimConfig overrides (TOML-shaped), training only
    curriculum: tuple[float, ...] = ()  #: maze densities, one stage each; () = the scenario's only

    def pipeline(self, target: str = DEFAULT_BOARD) -> Pipeline:
        return build_pipeline(self.encoder, self.actions, self.reflex, target=target_of(target),
                              decision_ticks=self.train.get("decision_ticks", 1))

    def train_config(self, episodes: int, stop_at_plateau: bool = False) -> TrainConfig:
        return TrainConfig(episodes=episodes, stop_at_plateau=stop_at_plateau, **self.train)

    def table_bytes(self) -> int:
        p = self.pipeline()
        return p.n_states * p.n_actions

    def describe(self) -> dict[str, Any]:
        """What the policy file records about the variant."""
        return {
            "name": self.name,
            "doc": self.doc,
            "train": dict(sorted(self.train.items())),
            "sim": self.sim,
            "curriculum": list(self.curriculum),
        }


_REFLEX = Reflex(gain=2.0, range_mm=300)
_HYBRID_TRAIN = {"layouts": "many", "shaping": 1.0, "shaping_kind": "progress", "average_last": 500}
_CAREFUL_TRAIN = {**_HYBRID_TRAIN, "collision_reward": -20.0, "gamma": 0.95}
#: the memory gate's learning: a decision every 10 ticks (0.2 s), gamma 0.99 per decision (20 s
#: ahead: far enough to see the goal behind a turn), alpha 0.1 -> 0.01
_GATE_TRAIN = {**_CAREFUL_TRAIN, "gamma": 0.99, "decision_ticks": 10, "alpha_end": 0.01}


def _hybrid(name: str, doc: str, train: dict[str, Any]) -> Variant:
    """One of the hybrids: a learned drive (the veer set, wide bins) over the classical BV's reflex."""
    return Variant(name, doc, encoder="wide", actions="veer", reflex=BV_REFLEX, train=train)


VARIANTS: dict[str, Variant] = {
    v.name: v
    for v in (
        Variant(
            "paper",
            "The paper's literal set-up: 40 states (min distance x 8 bearing sectors), its 4 actions "
            "(one sharp turn, to the left), a decision every 20 ms tick, +10/-5/-0.1 rewards, no "
            "shaping, trained on one maze layout.",
        ),
        Variant(
            "paper-stick",
            "The paper's set-up trained with sticking contacts (friction 1): what the first quick "
            "trial used. Evaluated, like every variant, in the scenario's own (sliding) world.",
            sim={"contact": "stick"},
        ),
        Variant(
            "contact",
            "paper + a contact/stall bit in the state (80 states): the robot can tell it is touching.",
            encoder="paper-contact",
        ),
        Variant(
            "both-sharp",
            "paper + a sharp right turn (5 actions), so escaping to either side is one action.",
            actions="both-sharp",
        ),
        Variant(
            "period",
            "paper with a decision every 10 ticks (0.2 s): gamma = 0.9 then looks ~2 s ahead instead "
            "of 0.2 s, and one action moves the robot far enough to change the state.",
            train={"decision_ticks": 10},
        ),
        Variant(
            "shaped",
            "paper + potential-based shaping F = gamma*Phi(s') - Phi(s), Phi = -10/m * distance to "
            "goal (Ng et al. 1999: leaves the optimal policy unchanged).",
            train={"shaping": 10.0},
        ),
        Variant(
            "many-layouts",
            "paper trained on a new random layout every episode instead of one maze.",
            train={"layouts": "many"},
        ),
        Variant(
            "hybrid",
            "paper + the crossed inhibitory BV reflex after the action (the paper's 'Q-learning "
            "enhanced BV'): the learned action sets the drive, the reflex still steers off walls.",
            reflex=_REFLEX,
        ),
        _hybrid(
            "hybrid-veer",
            "The classical BV's reflex (3.0/m over 60 cm) under a learned drive: forward, slow or a "
            "gentle veer, chosen every tick from the wide (0-60 cm) distance bins and the bearing; "
            "a new layout every episode, progress shaping 1/m, the mean of the last 500 tables.",
            _HYBRID_TRAIN,
        ),
        _hybrid(
            "hybrid-veer-period",
            "hybrid-veer deciding every 5 ticks (0.1 s). The firmware decides every tick, so this "
            "one is for the simulator only.",
            {**_HYBRID_TRAIN, "decision_ticks": 5},
        ),
        _hybrid(
            "hybrid-careful",
            "hybrid-veer with collisions priced at -20 instead of -5 and gamma 0.95 (it looks "
            "1/(1 - gamma) = 20 ticks, 0.4 s, ahead instead of 0.2 s), so a contact outweighs the "
            "time a detour costs.",
            _CAREFUL_TRAIN,
        ),
        Variant(
            "energy",
            "paper + an energy cost of 4 reward per joule drawn from the pack each tick (bvq.sim.power: "
            "Pololu LP 6V gearmotors, TB6612FNG, Mega + 2 Sharps): cruising at the forward action costs "
            "about 0.1 per tick more, pushing a wall about 0.25 (docs/energy.md).",
            train={"energy_cost": 4.0},
        ),
        Variant(
            "energy-period",
            "period + the energy cost, scaled to the longer decision: 0.4 reward per joule, so a cruising "
            "decision (0.2 s, ~0.25 J) again costs about one more step reward (docs/energy.md).",
            train={"decision_ticks": 10, "energy_cost": 0.4},
        ),
        _hybrid(
            "hybrid-energy",
            "hybrid-veer + the energy cost of 4 reward per joule drawn each tick (as `energy`): the "
            "energy-aware reward on hybrid-veer, the same set-up without it (docs/energy.md).",
            {**_HYBRID_TRAIN, "energy_cost": 4.0},
        ),
        _hybrid(
            "hybrid-careful-energy",
            "hybrid-careful + the energy cost of 4 reward per joule (as `hybrid-energy`): gamma 0.95 "
            "looks 1/(1 - gamma) = 20 ticks (0.4 s) ahead, twice hybrid-energy's 0.2 s, to test "
            "whether a longer horizon prices the longer episode that crawling costs (docs/energy.md).",
            {**_CAREFUL_TRAIN, "energy_cost": 4.0},
        ),
        Variant(
            "memory-gate",
            "The classical BV itself (its reflex, base speed and goal bias, in integers) with a learned "
            "gate on its goal bias, deciding every 10 ticks from the wide distance bins, the bearing "
            "and a 1 s memory of a near reading on the goal's side (80 states x 2 actions); the zero "
            "table is the BV, so learning starts at the baseline. hybrid-careful's rewards, gamma 0.99, "
            "alpha 0.1 -> 0.01.",
            encoder="wide-memory", actions="gate", reflex=BV_REFLEX, train=_GATE_TRAIN,
        ),
        Variant(
            "curriculum",
            "paper trained over maze densities 10% -> 25% -> 40% (equal thirds of the episodes).",
            curriculum=(0.1, 0.25, 0.4),
        ),
    )
}

#: What ``bvq train`` trains without ``--variant`` (see docs/training.md for why).
DEFAULT_VARIANT = "memory-gate"

#: The variants to choose from, and what each is for; every other one is the record of an
#: experiment in docs/training.md or docs/energy.md, kept so that their tables can be reproduced.
RECOMMENDED = {
    "memory-gate": "training a policy for the board: the shipped one, a learned gate on the classical BV that "
                   "starts as the BV",
    "hybrid-veer": "trying a new reward: a learned drive under the BV's reflex, deciding every tick (one seed's "
                   "table is a lottery: train several)",
    "paper": "reproducing the paper: its literal set-up (it learns no usable policy in this simulator)",
}


def get_variant(name: str | None) -> Variant:
    name = DEFAULT_VARIANT if name is None else name
    try:
        v = VARIANTS[name]
    except KeyError:
        raise BvqError(f"unknown variant {name!r} (choose from {', '.join(VARIANTS)})") from None
    if v.table_bytes() > MAX_TABLE_BYTES:  # pragma: no cover - guarded by a test over the registry
        raise BvqError(f"variant {name!r}: int8 table of {v.table_bytes()} bytes exceeds {MAX_TABLE_BYTES}")
    return v


def with_bv_gains(variant: Variant, base: float, k_inh: float, k_goal: float, range_mm: int) -> Variant:
    """``variant`` (a gate over the classical BV) over a BV with a robot's own gains (bvq.learn.tune):
    the gate's action set carries base and goal bias, the reflex the inhibition over its range."""
    if not variant.actions.startswith("gate"):
        raise BvqError(f"variant {variant.name!r} is not a gate over the classical BV: it takes no BV gains")
    reflex = Reflex(k_inh * 1000.0 / range_mm, int(range_mm))
    return dataclasses.replace(variant, actions=gate_name(base, k_goal), reflex=reflex)


def training_configs(variant: Variant, base) -> list:
    """The SimConfig of each curriculum stage (or the one training world), overrides applied."""
    cfg = apply_overrides(base, variant.sim) if variant.sim else base
    if not variant.curriculum:
        return [cfg]
    return [dataclasses.replace(cfg, maze=dataclasses.replace(cfg.maze, density=d)) for d in variant.curriculum]
