"""Baseline controllers: numeric kernels first (no simulator), then each drives to the goal."""

import math

import numpy as np
import pytest

from bvq.boards import target_of
from bvq.controllers.dwa import clearance, rollout
from bvq.controllers.geometry import DriveParams, box_distance, vw_to_pwm
from bvq.controllers.potential_fields import attraction, repulsion
from bvq.robot import DEFAULT


def test_rollout_straight_and_arc():
    xs, ys, ths, t = rollout(0.0, 0.0, 0.0, np.array([0.2, 0.2]), np.array([0.0, math.pi / 2]), 1.0, 4)
    assert xs[0, -1] == pytest.approx(0.2) and ys[0, -1] == pytest.approx(0.0)
    r = 0.2 / (math.pi / 2)  # quarter circle of radius v/w after 1 s
    assert xs[1, -1] == pytest.approx(r) and ys[1, -1] == pytest.approx(r) and ths[1, -1] == pytest.approx(math.pi / 2)


def test_clearance_boxes_and_movers():
    xs, ys, _, t = rollout(0.0, 0.0, 0.0, np.array([0.5]), np.array([0.0]), 1.0, 10)
    box = np.array([[1.0, -0.5, 1.5, 0.5]])
    assert clearance(xs, ys, t, box, np.zeros((0, 5)), 0.1)[0] == pytest.approx(0.5 - 0.1)
    # a disc coming head-on at 1 m/s from x = 1.5 meets the robot at t = 1 s; a still one does not
    mover = np.array([[1.5, 0.0, -1.0, 0.0, 0.05]])
    assert clearance(xs, ys, t, np.zeros((0, 4)), mover * [1, 1, 0, 1, 1], 0.1)[0] == pytest.approx(0.85)
    assert clearance(xs, ys, t, np.zeros((0, 4)), mover, 0.1)[0] < 0


def test_box_distance_inside_is_zero():
    d = box_distance(np.array([0.5, 2.0]), np.array([0.5, 0.5]), np.array([[0.0, 0.0, 1.0, 1.0]]))
    assert d[0, 0] == 0.0 and d[1, 0] == pytest.approx(1.0)


def test_vw_to_pwm_keeps_turn_radius_when_saturating():
    p = DriveParams(0.3, 0.15, 0.09)
    assert vw_to_pwm(0.3, 0.0, p) == (1.0, 1.0)
    l, r = vw_to_pwm(0.3, 2.0, p)
    assert r == 1.0 and l == pytest.approx((0.3 - 0.15) / (0.3 + 0.15))


def test_potential_field_forces():
    f = attraction(0.0, 0.0, 3.0, 4.0, 2.0)
    assert np.hypot(*f) == pytest.approx(2.0) and f[0] == pytest.approx(1.2)
    pts = np.array([[1.0, 0.0, 0.0]])
    far, gap = repulsion(0.0, 0.0, pts, 0.1, 0.5, 1.0)
    assert np.allclose(far, 0) and gap == pytest.approx(0.9)
    near, gap = repulsion(0.7, 0.0, pts, 0.1, 0.5, 1.0)
    assert near[0] < 0 and near[1] == pytest.approx(0.0) and gap == pytest.approx(0.2)
    # Khatib: k (1/d - 1/rho0) / d^2
    assert -near[0] == pytest.approx((1 / 0.2 - 1 / 0.5) / 0.2**2)


# --------------------------------------------------------------------------- in the simulator

def _empty_world(seed=3):
    from bvq.sim.config import apply_overrides, load_config
    from bvq.sim.world import World

    return World(apply_overrides(load_config("static"), {"maze": {"density": 0.0}}))


def _steer_table():
    """A hand-made Q-table for the paper pipeline: turn toward the goal sector, else forward."""
    from bvq.pipeline.spec import build_pipeline

    p = build_pipeline(target=target_of("arduino-mega"))
    q = []
    for s in range(p.n_states):
        b = s % 8  # bearing sector: 0 ahead, 1..3 left, 4 behind, 5..7 right
        best = 0 if b == 0 else 1 if b in (1, 2, 3) else 3 if b == 4 else 2
        q.append([1.0 if a == best else 0.0 for a in range(4)])
    return p, q


@pytest.mark.parametrize("name", ["classical_bv", "wall_follow", "astar", "potential_fields", "dwa",
                                  "qbv_float", "qbv_int8"])
def test_reaches_goal_in_empty_arena(name):
    from bvq.controllers.episode import run_episode
    from bvq.controllers.qbv import QBV
    from bvq.experiments.registry import make_controller

    world = _empty_world()
    if name.startswith("qbv"):
        p, q = _steer_table()
        ctrl = QBV(p, q, quantized=name.endswith("int8"))
    else:
        ctrl = make_controller(name)
    for seed in (11, 12):
        res = run_episode(world, ctrl, seed, seed)
        assert res.success, (name, seed, res)
        assert res.collisions == 0
        assert ctrl.memory_bytes() > 0
        assert res.decide_us > 0


def test_map_planners_know_more_than_the_bvs():
    from bvq.experiments.registry import make_controller

    assert "map" in make_controller("astar").knows and "velocities" in make_controller("dwa").knows
    assert "no map" in make_controller("wall_follow").knows


def test_corridor_layout_aisles():
    import bvq.sim.corridor  # noqa: F401
    from bvq.sim.config import load_config
    from bvq.sim.maze import generate_layout, is_solvable

    cfg = load_config("corridor")
    for seed in range(5):
        lay = generate_layout(cfg.maze, DEFAULT.radius_m, np.random.default_rng(seed))
        assert is_solvable(lay, DEFAULT.radius_m)
        shelves = sorted((r for r in lay.rects if r[0] == 0.0), key=lambda r: r[1])
        edges = [0.0] + [v for r in shelves for v in (r[1], r[3])] + [cfg.maze.arena_m]
        widths = [edges[i + 1] - edges[i] for i in range(0, len(edges), 2)]
        assert len(widths) >= 2
        assert all(0.9 - 1e-9 <= w <= 1.2 + 1e-9 for w in widths)
