"""The board's Sharp floor (bvq.pipeline.sensor_floor): its integer rule, its place in the tick,
and what it learns in the simulator on robots whose Sharps read off the typical curve."""

from bvq.boards import target_of
from bvq.pipeline import sensor_floor as sf
from bvq.pipeline import tick as tk

MEGA = target_of("arduino-mega")
P = tk.floor_params(MEGA)


def test_the_floor_units_on_the_mega_and_the_blue_pill():
    assert (P.nominal, P.start, P.low, P.rail, P.unit_shift) == (61, 122, 8, 7, 0)  # 0.30, 0.60, 0 V off the rail
    bp = tk.floor_params(target_of("stm32f103"))  # 12 bits at 3.3 V: a unit is 4 codes
    assert (bp.nominal, bp.start, bp.unit_shift) == (372 >> 2, 744 >> 2, 2)


def test_the_floor_falls_at_once_and_rises_only_after_256_windows():
    f = sf.Floor.boot(P)
    for adc in (300, 95, 200, 92, 150):
        f.see(P, 0, adc, True)
    assert f.f[0] == 92 and f.fix(P, 0, 92) == P.nominal and f.fix(P, 0, 300) == 300 - 31
    for _ in range(1000):
        f.see(P, 0, 200, False)  # ticks between decisions do not count
    assert f.c[0] == 1
    for _ in range(254):
        f.see(P, 0, 200, True)
    assert f.f[0] == 92 and f.c[0] == 255
    f.see(P, 0, 200, True)
    assert f.f[0] == 93 and f.c[0] == 0
    f.see(P, 0, 200, True)
    f.see(P, 0, 93, False)  # a reading as low as the estimate starts the count again
    assert f.c[0] == 0 and f.f[1] == P.start  # the other side untouched
    bp = tk.floor_params(target_of("stm32f103"))
    g = sf.Floor.boot(bp)
    g.see(bp, 0, 559, True)  # 0.45 V on 12 bits: unit 139
    assert g.f[0] == 139 and g.fix(bp, 0, 1000) == 1000 - ((139 - 93) << 2)


def test_rails_are_ignored_and_the_estimate_stays_in_its_band():
    f = sf.Floor.boot(P)
    for adc in (0, 3, 1020, 1023):  # a cut or shorted wire: the guard's, not a reading
        f.see(P, 0, adc, True)
    assert f.f[0] == P.start
    f.see(P, 0, P.rail + 1, True)
    assert f.f[0] == P.low
    assert f.fix(P, 0, 1023) == 1023 and f.fix(P, 0, 9) == 9 + (P.nominal - P.low)
    g = sf.Floor([P.start, P.start], [0, 0])
    for _ in range(3 * 256):
        g.see(P, 1, 500, True)
    assert g.f[1] == P.start
    h = sf.Floor([200, 200], [0, 0])
    assert h.fix(P, 0, 100) == 0  # clamped at 0


def test_the_tick_reads_corrected_codes_but_guards_the_raw_ones():
    from bvq.pipeline import learner as fx
    from bvq.robot import DEFAULT
    from bvq.robot.profile import odo_params

    on = tk.Online.start(fx.params(2, 2), [[0, 0], [0, 0]], None, P)
    board = tk.BoardState.start(odo_params(DEFAULT, MEGA.pwm_max), (0, 0), on)
    s = tk.sense(_pipe(), board, 92, 300, 0, 0)
    assert s.codes == (61, 300 - (122 - 61)) and on.floor.f == [92, 122]
    on.command(tk.PAUSE)
    tk.sense(_pipe(), board, 80, 80, 0, 0)
    assert on.floor.f == [92, 122]  # paused: nothing learned
    on.command(tk.RESET)
    assert on.floor.f == [P.start, P.start]


def _pipe():
    from bvq.pipeline.defaults import resolve_policy
    from bvq.pipeline.policy import load

    return load(resolve_policy(None)).pipeline(MEGA)


def test_a_robot_with_high_sharps_learns_their_floors():
    from bvq.learn.online import adapt
    from bvq.pipeline.defaults import resolve_policy
    from bvq.pipeline.policy import load
    from bvq.robot import DEFAULT
    from bvq.sim.config import apply_overrides, load_config
    from bvq.sim.world import World

    pol = load(resolve_policy(None))
    cfg = apply_overrides(load_config("static"), {"reality": {"sharp_shift_left_v": 0.15, "sharp_shift_right_v": -0.1}})
    world = World(cfg, pipeline=pol.pipeline(MEGA), robot=DEFAULT)
    learned, _ = adapt(pol, world, 3, seed=0, lp_kw={"table": False, "trim": False, "floor": True})
    f = learned.training["online"]["floor"]["f"]
    assert f == [MEGA.adc_code(0.45), MEGA.adc_code(0.20)]  # the floors of these two units, exactly
    assert "trim" not in learned.training["online"]


def test_the_classical_bv_drives_through_a_learned_calibration():
    from types import SimpleNamespace

    from bvq.controllers.base import Controller
    from bvq.controllers.calibrated import Calibrated
    from bvq.experiments.registry import CALIBRATED_BV, make_controller

    seen = []

    class Probe(Controller):
        name, knows = "probe", "two IR ranges"

        def reset(self, world):
            pass

        def act(self, world, sensing):
            seen.append((sensing.mm_left, sensing.mm_right))
            return 0.5, -0.5

        def memory_bytes(self):
            return 0

    online = {"trim": {"t": -256}, "floor": {"f": [92, 61], "params": vars(P)}}
    cal = Calibrated(Probe(), online)
    table = list(range(2000, 2000 - 1024, -1))  # a code's "distance", the same for both units
    world = SimpleNamespace(mm_table=table, mm_table_right=table)
    sensing = __import__("collections").namedtuple("S", "adc_left adc_right mm_left mm_right")(300, 300, 0, 0)
    assert cal.act(world, sensing) == (0.5, -0.5 * 768 / 1024)  # t < 0 slows the right wheel
    assert seen == [(2000 - (300 - 31), 2000 - 300)]  # the left unit reads 31 codes high
    assert make_controller(CALIBRATED_BV, SimpleNamespace(training={"online": online})).t == -256
