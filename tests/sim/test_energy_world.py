"""The energy meter on the real simulator: a robot pushing a wall draws near stall current."""

import pytest

from bvq.sim.config import SimConfig, apply_overrides
from bvq.sim.energy import EnergyMeter

pytest.importorskip("pymunk")
from bvq.sim.world import World  # noqa: E402


def test_pushing_a_wall_costs_more_than_driving_free():
    cfg = apply_overrides(SimConfig(), {"maze": {"density": 0.0}, "contact": "stick"})
    world = World(cfg)
    world.reset(3)
    meter = EnergyMeter.for_world(world)
    meter.start(world)
    free, stalled = [], []
    for k in range(1500):
        tick = world.step(0.8, 0.8)
        e = meter.update(world)
        if k < 50:
            continue  # accelerating
        (stalled if tick.contact and abs(world.velocity[0]) < 0.02 else free).append(e)
    assert len(free) > 20 and len(stalled) > 20
    p_free, p_stall = sum(free) / len(free) / cfg.dt_s, sum(stalled) / len(stalled) / cfg.dt_s
    assert p_stall > 2.0 * p_free
    assert meter.peak_current_a > 0.8 * meter.model.stall_current(0.8)
    # cruising at 0.8 on open floor: electronics plus about 2 x 0.8 x 5.46 V x 21 mA
    assert p_free == pytest.approx(meter.model.power(0.8, 0.8, 4.0, 4.0)[0], rel=0.05)
