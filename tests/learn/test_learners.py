"""Every registered learner converges to Q* on a small MDP, mutants of the update do not, and the
trainer makes every update through its learner.

The MDP is a deterministic corridor priced like the robot's task: states 0..4, the goal at 5
(terminal, +10), -0.1 per step, -5 per contact. Actions: forward (+1), back (-1; at 0 it bumps
the wall: a contact), wait (0) and leap (+2 at the price of a contact). Q* comes from value
iteration here; a learner's table must reach it within its stated ``tolerance`` after ε-greedy
episodes made with its own ``greedy`` and ``td_update``.
"""

from __future__ import annotations

import ast
import inspect
import textwrap

import numpy as np
import pytest

from bvq.learn import learners, qlearn
from bvq.learn.learners import FLOAT, LEARNERS
from bvq.learn.variants import get_variant
from bvq.pipeline import reference
from bvq.sim.config import SimConfig, apply_overrides
from bvq.sim.world import World

GOAL = 5
N_STATES, N_ACTIONS = GOAL + 1, 4
STEP, CONTACT, GOAL_REWARD = -0.1, -5.0, 10.0
ALPHA, GAMMA = 0.5, 0.9


def transition(s: int, a: int) -> tuple[float, int, bool]:
    s2 = min(max(s + (1, -1, 0, 2)[a], 0), GOAL)
    r = STEP + (CONTACT if a == 3 or (a == 1 and s == 0) else 0.0) + (GOAL_REWARD if s2 == GOAL else 0.0)
    return r, s2, s2 == GOAL


def q_star() -> list[list[float]]:
    q = [[0.0] * N_ACTIONS for _ in range(N_STATES)]
    for _ in range(10_000):
        new = [[0.0] * N_ACTIONS for _ in range(N_STATES)]
        for s in range(GOAL):
            for a in range(N_ACTIONS):
                r, s2, done = transition(s, a)
                new[s][a] = r if done else r + GAMMA * max(q[s2])
        change = max(abs(x - y) for rn, ro in zip(new, q) for x, y in zip(rn, ro))
        q = new
        if change < 1e-13:
            return q
    raise AssertionError("value iteration did not converge")


Q_STAR = q_star()


def learn(learner: learners.Learner, episodes: int = 2000, seed: int = 0) -> list[list[float]]:
    """ε-greedy (ε = 0.3) episodes from random starts, at most 30 steps each; the table in reward units."""
    rng = np.random.default_rng(seed)
    q = learner.zeros(N_STATES, N_ACTIONS)
    for _ in range(episodes):
        s = int(rng.integers(0, GOAL))
        for _ in range(30):
            a = int(rng.integers(0, N_ACTIONS)) if rng.random() < 0.3 else learner.greedy(q[s])
            r, s2, done = transition(s, a)
            learner.td_update(q, s, a, r, s2, done, ALPHA, GAMMA)
            if done:
                break
            s = s2
    return learner.values(q)


def max_error(learner: learners.Learner) -> float:
    q = learn(learner)
    return max(abs(q[s][a] - Q_STAR[s][a]) for s in range(GOAL) for a in range(N_ACTIONS))


def test_q_star_is_what_the_corridor_says():
    """The reference itself: forward is optimal everywhere, V(4) = -0.1 + 10, V(3) = -0.1 + 0.9 V(4)."""
    assert [reference.argmax(row) for row in Q_STAR[:GOAL]] == [0] * GOAL
    assert max(Q_STAR[4]) == pytest.approx(9.9)
    assert max(Q_STAR[3]) == pytest.approx(-0.1 + 0.9 * 9.9)
    assert Q_STAR[3][3] == pytest.approx(-5.1 + 10.0)  # the leap reaches the goal at a contact's price


@pytest.mark.parametrize("name", sorted(LEARNERS))
def test_learner_converges_to_q_star(name):
    learner = LEARNERS[name]
    assert max_error(learner) <= learner.tolerance
    q = learn(learner)
    assert [learner.greedy(row) for row in q[:GOAL]] == [0] * GOAL


@pytest.mark.parametrize("name", sorted(LEARNERS))
def test_greedy_is_the_pipelines_tie_rule(name):
    greedy = LEARNERS[name].greedy
    rng = np.random.default_rng(3)
    rows = [[0, 0, 0, 0], [1, 3, 3, 0], [-2, -1, -1, -1], [5, 5, 4, 5]]
    rows += rng.integers(-3, 4, size=(200, 5)).tolist()  # many ties
    for row in rows:
        assert greedy(row) == reference.argmax(row), row


# --------------------------------------------------------------------------- mutation check

class _Mutate(ast.NodeTransformer):
    """One mutation of ``td_update``'s source; ``hits`` counts where it applied."""

    def __init__(self, kind: str):
        self.kind, self.hits = kind, 0

    def visit_BinOp(self, node: ast.BinOp) -> ast.AST:
        self.generic_visit(node)
        bootstrap = (isinstance(node.op, ast.Add) and isinstance(node.right, ast.BinOp)
                     and isinstance(node.right.op, ast.Mult)
                     and any(isinstance(x, ast.Name) and x.id == "gamma" for x in (node.right.left, node.right.right)))
        if bootstrap and self.kind == "flipped-sign":  # r + gamma * best  ->  r - gamma * best
            self.hits += 1
            node.op = ast.Sub()
        elif bootstrap and self.kind == "no-bootstrap":  # r + gamma * best  ->  r
            self.hits += 1
            return node.left
        return node

    def visit_Name(self, node: ast.Name) -> ast.AST:
        constant = {"alpha-0": ("alpha", 0.0), "gamma-1": ("gamma", 1.0)}.get(self.kind)
        if constant and isinstance(node.ctx, ast.Load) and node.id == constant[0]:
            self.hits += 1
            return ast.copy_location(ast.Constant(constant[1]), node)
        return node


def mutant(kind: str | None) -> learners.Learner:
    """The float learner with its real ``td_update`` recompiled from source, mutated by ``kind``."""
    fn = FLOAT.td_update
    tree = ast.parse(textwrap.dedent(inspect.getsource(fn)))
    if kind is not None:
        m = _Mutate(kind)
        tree = ast.fix_missing_locations(m.visit(tree))
        assert m.hits == 1, f"mutation {kind} found {m.hits} places in td_update: update the test"
    ns = dict(fn.__globals__)
    exec(compile(tree, inspect.getsourcefile(fn), "exec"), ns)
    return FLOAT._replace(td_update=ns[fn.__name__])


def test_recompiled_update_still_converges():
    """The mutants below fail because of their mutation, not because of the recompiling."""
    learner = mutant(None)
    assert learner.td_update is not FLOAT.td_update
    assert max_error(learner) <= FLOAT.tolerance


@pytest.mark.parametrize("kind", ["flipped-sign", "alpha-0", "gamma-1", "no-bootstrap"])
def test_convergence_check_rejects_a_broken_update(kind):
    assert max_error(mutant(kind)) > FLOAT.tolerance


# --------------------------------------------------------------------------- the trainer uses it

def test_trainer_makes_every_update_through_its_learner():
    """A counting learner: one td_update per decision, and the same table as the default run."""
    cfg = apply_overrides(SimConfig(), {"max_steps": 80})
    pipe = get_variant("paper").pipeline()
    calls = []

    def counting(*args):
        calls.append(args[1])
        return learners.td_update(*args)

    tcfg = qlearn.TrainConfig(episodes=3)
    plain = qlearn.train([World(cfg, pipe)], pipe, tcfg, seed=2)
    spied = qlearn.train([World(cfg, pipe)], pipe, tcfg, seed=2, learner=FLOAT._replace(td_update=counting))
    assert len(calls) == sum(row.steps for row in spied.log)  # decision_ticks = 1: one decision per tick
    assert spied.q == plain.q and spied.log == plain.log
    flipped = qlearn.train([World(cfg, pipe)], pipe, tcfg, seed=2, learner=mutant("flipped-sign"))
    assert flipped.q != plain.q
