"""Each stage file of the C core (``firmware_templates/stages/``), compiled on its own on host gcc
with the core's header and only the data it reads, against its Python module on many inputs.

``bvq verify`` proves the whole core; these hold each stage to its twin alone, so a stage can be
read, changed and tested without the rest. Each stage also has a planted bug here that its check
must see (a check that passes a broken stage checks nothing).
"""

from __future__ import annotations

import random
import subprocess
from dataclasses import replace
from pathlib import Path

import pytest
from toolchain import require

from bvq.boards import BARE_CORE, target_of
from bvq.errors import BvqError
from bvq.codegen import core, render
from bvq.codegen import export as ex
from bvq.codegen.online import OnlineOptions, floor_for, trim_for
from bvq.pipeline import reference, spec, tick, trig, wheel_dir
from bvq.pipeline.quantize import quantize
from bvq.pipeline.actions import Reflex
from bvq.pipeline.encoders import ENCODERS
from bvq.pipeline.odometry import Odometry
from bvq.pipeline.sensor_floor import Floor
from bvq.pipeline.trim import Trim
from bvq.robot import DEFAULT
from bvq.robot.profile import Bumper, OdometryCal, odo_params
from bvq.verify.random_policy import make as random_policy

pytestmark = pytest.mark.toolchain

#: the ADC widths the registry's boards have (10-bit AVR, 12-bit STM32)
TARGETS = ("arduino-mega", "stm32f103")
#: every product of the reflex (core.reflex_mul), the goal bias's gate, and none
ACTIONS = [("veer", None), ("veer", Reflex(3.0, 600)), ("paper", Reflex(0.5, 300)), ("veer", Reflex(4.0, 250)),
           ("spin-reverse", Reflex(-1.0, 300)), ("gate", Reflex(2.0, 300)), ("veer", Reflex(6.0, 300)),
           ("gate", Reflex(6.0, 300)),
           # a tuned gate whose goal bias turns past PWM_MAX: byte products, both clamps (Mega)
           ("gate-b0.8-g0.35", Reflex(1.2 * 1000 / 450, 450)), ("gate-b0.8-g0.35", Reflex(6.0, 300))]
HEAD = '#include "bvq_policy.h"\n#include "bvq_flash.h"\n#include <stdio.h>\n'


def stage_dir(tmp: Path, policy, target: str, robot=DEFAULT, online=None) -> tuple[Path, dict]:
    """The export's files for a bare core deciding with ``target``'s ADC, and its core context."""
    opts = ex.ExportOptions(header_target=target, robot=robot, online=online)
    files, qz = ex.render_files(policy, BARE_CORE, opts)
    tmp.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        if name != "bvq_policy.c":  # the stage alone: never the translation unit that joins them
            (tmp / name).write_text(text)
    pipe = policy.pipeline(target_of(target))
    return tmp, core.core_context(pipe, qz, ex.policy_sha(policy), policy.variant, robot)


def run_c(d: Path, harness: str, lines: list[str], plant: tuple[str, str, str] | None = None) -> list[list[int]]:
    """Compile ``harness`` (which includes the stage) warning-free, feed it ``lines`` on stdin and
    read one row of integers per line back; ``plant`` = (file, old, new) breaks the stage first."""
    require("gcc")
    if plant:
        f, old, new = plant
        text = (d / f).read_text()
        assert old in text, (f, old)
        (d / f).write_text(text.replace(old, new))
    (d / "harness.c").write_text(harness)
    exe = d / "harness"
    subprocess.run(["gcc", "-O2", "-std=c99", "-Wall", "-Wextra", "-Werror", "-I", str(d), "-o", str(exe),
                    str(d / "harness.c")], check=True, capture_output=True, text=True)
    out = subprocess.run([str(exe)], input="\n".join(lines) + "\n", capture_output=True, text=True, check=True)
    return [[int(x) for x in row.split()] for row in out.stdout.splitlines()]


def main(decl: str, scan: str, body: str) -> str:
    return f"int main(void)\n{{\n  {decl}\n  while ({scan}) {{\n    {body}\n  }}\n  return 0;\n}}\n"


# -- bvq_lut.h: pipeline/lut.py and reference.adc_to_mm ---------------------------------------

def lut_harness(ctx: dict) -> str:
    return (HEAD + f"#define BVQ_LUT_SHIFT {ctx['lut_shift']}\n#define BVQ_LUT_STEP8 {int(ctx['lut_step8'])}\n"
            + ctx["lut_table"] + '\n#include "bvq_lut.h"\n'
            + main("unsigned a;", 'scanf("%u", &a) == 1', 'printf("%u\\n", bvq_adc_to_mm((uint16_t)a));'))


def lut_check(tmp: Path, target: str, plant=None, every: int = 0) -> int:
    """Mismatches of bvq_mm against the reference on every code; ``every``: the LUT compact."""
    d, ctx = stage_dir(tmp, random_policy(), target)
    p = random_policy().pipeline(target_of(target))
    if every:
        ctx = core.core_context(p, quantize(random_policy().q), "0" * 64, "x", DEFAULT, lut_every=every)
        (d / "bvq_lut.h").write_text(render.render("stages/bvq_lut.h", ctx))
    top = p.target.adc_max
    codes = list(range(top + 64))  # and past full scale, which the guard clamps
    got = run_c(d, lut_harness(ctx), [str(c) for c in codes], plant)
    return sum(g != [reference.adc_to_mm(p, min(c, top))] for g, c in zip(got, codes)) + abs(len(got) - len(codes))


@pytest.mark.parametrize("target", TARGETS)
def test_lut_stage_is_its_twin_on_every_code(tmp_path, target):
    assert lut_check(tmp_path, target) == 0


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("every", (2, 4, 8, 16))
def test_compact_lut_stage_is_its_twin_on_every_code(tmp_path, target, every):
    """An online export's LUT, anchors every ``every`` knots and byte steps: the same mm."""
    assert lut_check(tmp_path, target, every=every) == 0


def test_compact_lut_check_sees_a_planted_bug_and_refuses_a_spacing_not_a_power_of_2(tmp_path):
    assert lut_check(tmp_path, "arduino-mega", ("bvq_lut.h", "u; j; j--) {", "u; j > 1u; j--) {"), every=4) > 0
    assert lut_check(tmp_path / "a", "arduino-mega", ("bvq_lut.h", "[i / 4u]", "[i / 4u + 1u]"), every=4) > 0
    with pytest.raises(BvqError, match="every 2\\^k-th knot, not every 6th"):
        core.lut_context(random_policy().pipeline(target_of("arduino-mega")), 6)


def test_lut_stage_16_bit_path_is_its_twin(tmp_path, monkeypatch):
    """A LUT step over a byte takes bvq_mm's 16-bit product (BVQ_LUT_STEP8 0): exact too."""
    real = spec.build_lut
    monkeypatch.setattr(spec, "build_lut", lambda t: tuple(3 * v for v in real(t)))
    _, ctx = stage_dir(tmp_path, random_policy(), "arduino-mega")
    assert not ctx["lut_step8"]
    assert lut_check(tmp_path / "x", "arduino-mega") == 0


def test_lut_stage_check_sees_a_planted_bug(tmp_path):
    # the clamps to the knots between the plateaus, the interpolation
    assert lut_check(tmp_path, "arduino-mega", ("bvq_lut.h", "adc = 656u;", "adc = 655u;")) > 0
    assert lut_check(tmp_path / "h", "arduino-mega", ("bvq_lut.h", "if (adc < ", "if (adc < 16u + ")) > 0
    assert lut_check(tmp_path / "b", "arduino-mega", ("bvq_flash.h", "(a) * (b)) >> 8", "(a) * (b)) >> 7")) > 0


def test_lut_stage_keeps_only_the_knots_between_the_plateaus(tmp_path):
    """The Sharp's far and near plateaus are constants in bvq_mm, not table rows: the Mega keeps
    knots 5..42 of 65 (76 B of flash, not 130), the Blue Pill 7..62."""
    for target, (head, tail) in (("arduino-mega", (5, 41)), ("stm32f103", (7, 61))):
        _, ctx = stage_dir(tmp_path / target, random_policy(), target)
        span = ctx["lut_sides"][0][2]
        assert (span["head"], span["tail"], len(span["knots"])) == (head, tail, tail - head + 2)
        assert f"bvq_lut[{tail - head + 2}]" in ctx["lut_table"]


# -- bvq_encoders.h: pipeline/encoders.py, features.py and reference.encode -------------------

def encode_inputs(p, n: int, seed: int) -> list[tuple[int, int, int, int]]:
    """Random inputs plus every distance edge and its neighbour, on each side."""
    rng = random.Random(seed)
    lo, hi = min(p.lut), max(p.lut)
    out = [(rng.randint(lo, hi), rng.randint(lo, hi), rng.randint(0, 65535), rng.randint(0, 255)) for _ in range(n)]
    for f in p.encoder.features:
        for e in f.edges:
            out += [(e - 1, e, rng.randint(0, 65535), 1), (e, e - 1, 0, 2), (e, e, 32768, 3)]
    return out


def encode_check(tmp: Path, encoder: str, target: str, plant=None) -> int:
    pol = random_policy(encoder)
    d, _ = stage_dir(tmp, pol, target)
    p = pol.pipeline(target_of(target))
    v = encode_inputs(p, 4000, 1)
    harness = HEAD + '#include "bvq_encoders.h"\n' + main(
        "unsigned l, r, b, f;", 'scanf("%u %u %u %u", &l, &r, &b, &f) == 4',
        'printf("%u\\n", bvq_encode((uint16_t)l, (uint16_t)r, (uint16_t)b, (uint8_t)f));')
    got = run_c(d, harness, [" ".join(map(str, x)) for x in v], plant)
    return sum(g != [reference.encode(p, *x)] for g, x in zip(got, v)) + abs(len(got) - len(v))


@pytest.mark.parametrize("encoder", sorted(ENCODERS))
def test_encoder_stage_is_its_twin(tmp_path, encoder):
    assert encode_check(tmp_path, encoder, "arduino-mega") == 0


def test_encoder_stage_check_sees_a_planted_bug(tmp_path):
    assert encode_check(tmp_path, "side-contact", "arduino-mega", ("bvq_encoders.h", "mm_r < mm_l", "mm_r <= mm_l")) > 0


# -- bvq_actions.h: pipeline/actions.py and reference.cut, goal_turn, duty --------------------

DUTY = """#if defined(BVQ_GOAL_SHIFT)
    bvq_duty((uint8_t)a, bvq_cut((uint16_t)r), bvq_cut((uint16_t)l),
             bvq_turn((uint8_t)a, bvq_goal_w((uint16_t)l, (uint16_t)r), (uint16_t)b), &dl, &dr);
#elif defined(BVQ_REFLEX_GAIN_Q8)
    (void)b;
    bvq_duty((uint8_t)a, bvq_cut((uint16_t)r), bvq_cut((uint16_t)l), &dl, &dr);
#else
    (void)b; (void)l; (void)r;
    bvq_duty((uint8_t)a, &dl, &dr);
#endif
    printf("%d %d\\n", dl, dr);"""


def duty_check(tmp: Path, actions: str, reflex, target: str, plant=None) -> int:
    pol = random_policy("wide", actions, reflex)
    d, _ = stage_dir(tmp, pol, target)
    p = pol.pipeline(target_of(target))
    rng = random.Random(2)
    lo, hi = min(p.lut), max(p.lut)
    v = [(rng.randrange(p.n_actions), rng.randint(lo, hi), rng.randint(lo, hi), rng.randint(0, 65535))
         for _ in range(4000)]
    v += [(a, m, m, b) for a in range(p.n_actions) for m in (lo, p.reflex_range_mm - 1, p.reflex_range_mm, hi)
          if lo <= m <= hi for b in (0, 16384, 32768, 49152)]
    harness = HEAD + '#include "bvq_actions.h"\n' + main(
        "unsigned a, l, r, b; int16_t dl, dr;", 'scanf("%u %u %u %u", &a, &l, &r, &b) == 4', DUTY)
    got = run_c(d, harness, [" ".join(map(str, x)) for x in v], plant)
    want = [list(reference.duty(p, a, l, r, b)) for a, l, r, b in v]
    return sum(g != w for g, w in zip(got, want)) + abs(len(got) - len(v))


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("actions,reflex", ACTIONS, ids=lambda x: str(x))
def test_actions_stage_is_its_twin(tmp_path, actions, reflex, target):
    assert duty_check(tmp_path, actions, reflex, target) == 0


def test_actions_stage_check_sees_a_planted_bug(tmp_path):
    assert duty_check(tmp_path, "gate", Reflex(2.0, 300), "arduino-mega",
                      ("bvq_actions.h", "? (int16_t)-turn\n      : (int16_t)turn",
                       "? (int16_t)turn\n      : (int16_t)-turn")) > 0
    # the reflex's two-product cut (3.0/m over 600 mm: a proximity over a byte)
    assert duty_check(tmp_path / "c", "veer", Reflex(3.0, 600), "arduino-mega",
                      ("bvq_flash.h", "* (uint8_t)(p)) >> 8", "* (uint8_t)(p)) >> 7")) > 0
    # the goal bias's two products as high bytes (the Mega's shift 9 >= 8)
    assert duty_check(tmp_path / "g", "gate", Reflex(2.0, 300), "arduino-mega",
                      ("bvq_flash.h", "* (uint16_t)(c)) >> 8", "* (uint16_t)(c)) >> 7")) > 0
    # an action without a goal gain turns by nothing: skipping the products must keep it so
    assert duty_check(tmp_path / "k", "gate", Reflex(2.0, 300), "arduino-mega",
                      ("bvq_actions.h", "return 0; /* no goal gain", "return 1; /* no goal gain")) > 0


def test_actions_stage_leaves_the_clamp_out_only_where_it_cannot_bite(tmp_path, monkeypatch):
    """The export proves the lower clamp unreachable before it leaves it out (the shipped gate
    on the Mega: 204 - 25 - 405 >= -255); where a cut can reach it (veer, 3.0/600 mm) the clamp
    stays, and leaving it out there is caught by the twin check."""
    mega = target_of("arduino-mega")
    assert core.clamp_free(random_policy("wide", "gate", Reflex(2.0, 300)).pipeline(mega))
    assert not core.clamp_free(random_policy("wide", "veer", Reflex(3.0, 600)).pipeline(mega))
    monkeypatch.setattr(core, "clamp_free", lambda p: True)
    assert duty_check(tmp_path, "veer", Reflex(3.0, 600), "arduino-mega") > 0


# -- bvq_trig.h: pipeline/trig.py -------------------------------------------------------------

def trig_harness() -> str:
    tables = core.robot_context(DEFAULT, 255)
    body = """if (op == 's') {
      printf("%d\\n", bvq_sin_q14((uint16_t)x));
    } else {
      printf("%u\\n", bvq_atan2((int16_t)x, (int16_t)y));
    }"""
    return ('#include "bvq_flash.h"\n#include <stdio.h>\n' + tables["sin_table"] + "\n" + tables["atan_table"]
            + '\n#include "bvq_trig.h"\n' + main("char op; int x, y;", 'scanf(" %c %d %d", &op, &x, &y) == 3', body))


def trig_check(tmp: Path, plant=None) -> int:
    rng = random.Random(3)
    edge = (-32768, -32767, -1, 0, 1, 4095, 4096, 32767)
    pairs = [(rng.randint(-32768, 32767), rng.randint(-32768, 32767)) for _ in range(20000)]
    pairs += [(y, x) for y in edge for x in edge] + [(rng.randint(-9, 9), rng.randint(-9, 9)) for _ in range(500)]
    lines = [f"s {a} 0" for a in range(65536)] + [f"a {y} {x}" for y, x in pairs]
    want = [[trig.sin_q14(a)] for a in range(65536)] + [[trig.atan2_bam(y, x)] for y, x in pairs]
    tmp.mkdir(parents=True, exist_ok=True)
    (tmp / "bvq_flash.h").write_text((render.template_dir() / "stages" / "bvq_flash.h").read_text())
    (tmp / "bvq_trig.h").write_text((render.template_dir() / "stages" / "bvq_trig.h").read_text())
    got = run_c(tmp, trig_harness(), lines, plant)
    return sum(g != w for g, w in zip(got, want)) + abs(len(got) - len(want))


def test_trig_stage_is_its_twin_on_every_angle(tmp_path):
    assert trig_check(tmp_path) == 0


def test_trig_stage_check_sees_a_planted_bug(tmp_path):
    assert trig_check(tmp_path, ("bvq_trig.h", "return 4096u;", "return 4095u;")) > 0


# -- bvq_odometry.h: pipeline/odometry.py -----------------------------------------------------

ODO = """#ifndef BVQ_ODO_HELD_Q8
#define HELD
#else
#define HELD , (uint8_t)h
#endif
#if BVQ_ODO_OPEN_LOOP
    bvq_odo_advance(&o, (int16_t)l, (int16_t)r HELD);
#else
    bvq_odo_advance(&o, (int16_t)(uint16_t)((uint16_t)l - o.prev_l),
                    (int16_t)(uint16_t)((uint16_t)r - o.prev_r) HELD);
    o.prev_l = (uint16_t)l;
    o.prev_r = (uint16_t)r;
#endif
    printf("%ld %ld %lu %d\\n", (long)o.x, (long)o.y, (unsigned long)o.th, bvq_mm16(o.x));"""


def odo_check(tmp: Path, robot, plant=None) -> int:
    d, ctx = stage_dir(tmp, random_policy(), "arduino-mega", robot)
    op = odo_params(robot, 255)
    rng = random.Random(4)
    seq, a, b = [], 0, 0
    for _ in range(5000):
        if op.open_loop:  # the duties driven, within +-PWM_MAX
            a, b = rng.randint(-255, 255), rng.randint(-255, 255)
        else:  # counters that wrap, now and then by more than DMAX
            a, b = (a + rng.randint(-40, 90)) & 0xFFFF, (b + rng.choice((-900, 5, 30, 90, 900))) & 0xFFFF
        seq.append((a, b, rng.random() < 0.3))  # the bumper pressed on 30 % of the ticks
    harness = (HEAD + ctx["sin_table"] + "\n" + ctx["atan_table"] + '\n#include "bvq_odometry.h"\n'
               + main("bvq_odo_t o = {0}; int l, r, h;", 'scanf("%d %d %d", &l, &r, &h) == 3', ODO))
    got = run_c(d, harness, [f"{x} {y} {int(h)}" for x, y, h in seq], plant)
    o = Odometry(op)
    o.reset(0, 0)
    want = []
    for x, y, h in seq:
        o.step(x, y, h)
        want.append([o.x, o.y, o.th, o.pose_mm[0]])
    return sum(g != w for g, w in zip(got, want)) + abs(len(got) - len(want))


BLIND = replace(DEFAULT, encoders=replace(DEFAULT.encoders, kind="none"))
#: wheels of their own radii and a measured track (the profile's [odometry]): the per-wheel branch
CALIBRATED = replace(DEFAULT, odometry=OdometryCal(59.1, 61.4, 154.2))


@pytest.mark.parametrize("robot", [DEFAULT, BLIND, CALIBRATED, replace(BLIND, odometry=CALIBRATED.odometry)],
                         ids=["encoders", "open-loop", "calibrated", "calibrated-open-loop"])
def test_odometry_stage_is_its_twin(tmp_path, robot):
    assert odo_params(robot, 255).per_wheel == (robot is not DEFAULT and robot is not BLIND)
    assert odo_check(tmp_path, robot) == 0


def test_per_wheel_odometry_check_sees_a_planted_bug(tmp_path):
    """The right wheel moved by the left wheel's constant (replaces every use of KDR in the stage)."""
    assert odo_check(tmp_path, CALIBRATED, ("bvq_odometry.h", "BVQ_ODO_KDR", "BVQ_ODO_KD")) > 0


#: a bumper the odometry reads (keeps 3/8 of a pressed step's distance), with encoders and open loop
BUMPER = replace(DEFAULT, bumper=Bumper(fitted=True, odometry_share=0.375))


@pytest.mark.parametrize("robot", [BUMPER, replace(BLIND, bumper=BUMPER.bumper)], ids=["encoders", "open-loop"])
def test_a_bumper_odometry_stage_is_its_twin(tmp_path, robot):
    assert odo_params(robot, 255).held_q8 == 96
    assert odo_check(tmp_path, robot) == 0


@pytest.mark.parametrize("plant", [("if (held) {", "if (!held) {"), (">> 8);\n  }", ">> 7);\n  }")],
                         ids=["inverted", "wrong-shift"])
def test_a_bumper_odometry_check_sees_a_planted_bug(tmp_path, plant):
    assert odo_check(tmp_path, BUMPER, ("bvq_odometry.h", *plant)) > 0


def test_odometry_stage_check_sees_a_planted_bug(tmp_path):
    assert odo_check(tmp_path, DEFAULT, ("bvq_odometry.h", "(dth >> 1)", "(dth >> 2)")) > 0


# -- bvq_tick.h: pipeline/tick.py (the rail guard, the memory, the decision period) -----------

TICK = """t.adc_left = (uint16_t)l;
    t.adc_right = (uint16_t)r;
    t.bearing = (uint16_t)b;
    t.flags = (uint8_t)f;
    bvq_sense_guard(&s, &t);
    printf("%u %u %u %u %u ", s.guard, t.fault, t.mem_left, t.mem_right, t.flags & BVQ_FLAG_BLOCKED);
    t.arrived = (uint8_t)arr;
    t.d.mm_left = (uint16_t)ml;
    t.d.mm_right = (uint16_t)mr;
    t.d.action = (uint8_t)a;
    t.d.duty_left = (int16_t)dl;
    t.d.duty_right = (int16_t)dr;
    bvq_settle(&s, &t);
    printf("%u %d %d %d %d\\n", t.d.action, t.d.duty_left, t.d.duty_right, t.pwm_left, t.pwm_right);"""


def tick_inputs(p, n: int, seed: int) -> list[tuple[int, ...]]:
    """Ticks with runs at a rail, near and far readings, random bearings and actions."""
    rng = random.Random(seed)
    top, out = p.target.adc_max, []
    for _ in range(n):
        l, r = (rng.choice((0, 2, top, top - 3, rng.randint(0, top), rng.randint(top // 2, top)))
                for _ in range(2))
        if rng.random() < 0.7 and out:  # runs: the guard and the memory count over ticks
            l, r = out[-1][0], out[-1][1]
        out.append((l, r, rng.choice((0, 1, 16384, 32768, 32769, rng.randint(0, 65535))), rng.randint(0, 3),
                    rng.random() < 0.1, rng.randrange(p.n_actions)))
    return out


def tick_check(tmp: Path, plant=None) -> int:
    pol = random_policy("wide-memory", "veer", Reflex(2.0, 300))
    pol.training = {"decision_ticks": 5}
    d, ctx = stage_dir(tmp, pol, "arduino-mega")
    p = pol.pipeline(target_of("arduino-mega"))
    lines, want = [], []
    guard, mem, held = 0, tick.Memory(), tick.Hold()
    for l, r, b, f, arr, a in tick_inputs(p, 6000, 5):
        ml, mr = reference.adc_to_mm(p, l), reference.adc_to_mm(p, r)
        dl, dr = reference.duty(p, a, ml, mr, b)
        lines.append(f"{l} {r} {b} {f} {int(arr)} {ml} {mr} {a} {dl} {dr}")
        guard = tick.guard_update(p, guard, l, r)
        blocked = tick.memory_update(p, mem, l, r, b)
        out = tick.hold(p, held, reference.Decision(ml, mr, 0, a, dl, dr), b)
        fault = guard >= tick.FAULT_TICKS
        pwm = (0, 0) if fault or arr else (out.duty_left, out.duty_right)
        want.append([guard, int(fault), mem.left, mem.right, blocked, out.action, out.duty_left, out.duty_right, *pwm])
    harness = (HEAD + ctx["sin_table"] + "\n" + ctx["atan_table"] + '\n#include "bvq_tick.h"\n' + main(
        "bvq_state_t s; bvq_tick_t t = {0}; int l, r, b, f, arr, ml, mr, a, dl, dr;\n  bvq_reset(&s, 0, 0);",
        'scanf("%d %d %d %d %d %d %d %d %d %d", &l, &r, &b, &f, &arr, &ml, &mr, &a, &dl, &dr) == 10', TICK))
    got = run_c(d, harness, lines, plant)
    return sum(g != w for g, w in zip(got, want)) + abs(len(got) - len(want))


def test_tick_stage_is_its_twin(tmp_path):
    assert tick_check(tmp_path) == 0


PLANTED_TICK = [("s->guard++;", "s->guard += 2;"), ("s->hold--;", ""),
                ("? BVQ_MEM_HOLD : s->mem_l ? s->mem_l - 1u", "? BVQ_MEM_HOLD : s->mem_l ? s->mem_l")]


@pytest.mark.parametrize("old,new", PLANTED_TICK, ids=["guard", "hold", "memory"])
def test_tick_stage_check_sees_a_planted_bug(tmp_path, old, new):
    assert tick_check(tmp_path, ("bvq_tick.h", old, new)) > 0


# -- bvq_trim.h and bvq_sensor_floor.h: pipeline/trim.py and sensor_floor.py (online exports) --

def online_policy():
    """The stages' online export decides every tenth tick, as the shipped policy does."""
    pol = random_policy()
    pol.training = {"decision_ticks": 10}
    return pol


TRIM = """t.enc_left = (uint16_t)el;
    t.enc_right = (uint16_t)er;
    if (dec) {
      s.learn.paused = (uint8_t)pz;
      bvq_trim_close(&s, &t);
    }
    t.pwm_left = (int16_t)dl;
    t.pwm_right = (int16_t)dr;
    bvq_trim_drive(&s.trim, &t);
    printf("%d %d %d %u %u %u %u\\n", t.pwm_left, t.pwm_right, s.trim.t, s.trim.cl, s.trim.cr, s.trim.ul,
           s.trim.ur);"""


def trim_check(tmp: Path, plant=None) -> int:
    """A robot whose left wheel is 12 % stronger, counted by its encoders, decision ticks every
    tenth, paused now and then: the C's driven duties and trim state against trim.Trim's."""
    d, _ = stage_dir(tmp, online_policy(), "arduino-mega", online=OnlineOptions())
    tp = trim_for(online_policy(), OnlineOptions(), DEFAULT, 255)
    rng, w, enc, lines, want = random.Random(6), Trim(), [0, 0], [], []
    w.start(0, 0)
    for k in range(8000):
        dec, paused = k % 10 == 0, rng.random() < 0.05
        duty = (rng.randint(-60, 255), rng.randint(-60, 255))
        lines.append(f"{enc[0]} {enc[1]} {int(dec)} {int(paused)} {duty[0]} {duty[1]}")
        if dec:
            w.close(tp, enc[0], enc[1], not paused)
        driven = w.apply(*duty)
        w.drove(*driven)
        want.append([*driven, w.t, w.cl, w.cr, w.ul, w.ur])
        enc = [(enc[0] + (driven[0] * 9 >> 6)) & 0xFFFF, (enc[1] + (driven[1] * 8 >> 6)) & 0xFFFF]
    harness = HEAD + '#include "bvq_trim.h"\n' + main(
        "static bvq_state_t s; bvq_tick_t t = {0}; int el, er, dec, pz, dl, dr;\n  bvq_trim_start(&s.trim, 0, 0);",
        'scanf("%d %d %d %d %d %d", &el, &er, &dec, &pz, &dl, &dr) == 6', TRIM)
    got = run_c(d, harness, lines, plant)
    assert want[-1][2] != 0  # the trim moved: the check covers its steps
    return sum(g != w_ for g, w_ in zip(got, want)) + abs(len(got) - len(want))


def test_trim_stage_is_its_twin(tmp_path):
    assert trim_check(tmp_path) == 0


def test_trim_stage_check_sees_a_planted_bug(tmp_path):
    assert trim_check(tmp_path, ("bvq_trim.h", "(512L - (int32_t)(d) * (k))", "(511L - (int32_t)(d) * (k))")) > 0


FLOOR = """s.learn.paused = (uint8_t)pz;
    s.learn.due = (uint8_t)due;
    a = (uint16_t)adc;
    bvq_floor_read(&s, (uint8_t)side, &a, (uint8_t)rail);
    printf("%u %u %u\\n", a, s.floor.f[side], s.floor.c[side]);"""


@pytest.mark.parametrize("target", TARGETS)
def test_floor_stage_is_its_twin(tmp_path, target):
    assert floor_check(tmp_path, target) == 0


def test_floor_stage_check_sees_a_planted_bug(tmp_path):
    plant = ("bvq_sensor_floor.h", "++s->floor.c[side] == 0", "++s->floor.c[side] == 1")
    assert floor_check(tmp_path, "arduino-mega", plant) > 0


def floor_check(tmp: Path, target: str, plant=None) -> int:
    """Readings near and under the floor, at the rails, decision ticks and pauses, each side."""
    d, ctx = stage_dir(tmp, online_policy(), target, online=OnlineOptions())
    fp = floor_for(OnlineOptions(), target_of(target), ctx["rail"])
    rng, fl, lines, want = random.Random(7), Floor.boot(fp), [], []
    unit = 1 << fp.unit_shift
    for k in range(30000):
        side, paused, due = k & 1, rng.random() < 0.02, rng.choice((0, 1, 1, 2))
        adc = rng.choice((rng.randint(0, fp.adc_max), (fp.low + rng.randint(-3, 3)) * unit,
                          (fp.start + rng.randint(-3, 3)) * unit, rng.randint(0, fp.rail + 1), fp.adc_max))
        adc = max(0, min(fp.adc_max, adc))
        rail = adc <= fp.rail or adc >= fp.adc_max - fp.rail
        lines.append(f"{side} {adc} {int(rail)} {int(paused)} {due}")
        if not paused:
            fl.see(fp, side, adc, due == 1)
        want.append([fl.fix(fp, side, adc), fl.f[side], fl.c[side]])
    harness = HEAD + '#include "bvq_sensor_floor.h"\n' + main(
        "static bvq_state_t s; uint16_t a; int side, adc, rail, pz, due;\n"
        "  s.floor.f[0] = s.floor.f[1] = BVQ_FLOOR_START;",
        'scanf("%d %d %d %d %d", &side, &adc, &rail, &pz, &due) == 5', FLOOR)
    got = run_c(d, harness, lines, plant)
    return sum(g != w for g, w in zip(got, want)) + abs(len(got) - len(want))


# -- bvq_wheel_dir.h: pipeline/wheel_dir.py ----------------------------------------------------

def wheel_dir_check(tmp: Path, plant=None) -> int:
    """Every duty against every estimate it can meet (-64..63) at five K from the fastest motor to
    the slowest, then random ones: the C's next estimate against ``wheel_dir.lag``."""
    robot = replace(DEFAULT, encoders=replace(DEFAULT.encoders, kind="single"))
    d, ctx = stage_dir(tmp, random_policy(), "arduino-mega", robot=robot)
    assert ctx["wheel_dir"] == wheel_dir.lag_k(DEFAULT.drive.motor_tau_s)
    rng = random.Random(8)
    cases = [(k, w, pwm) for k in (1, 2, 46, 128, 255) for w in range(-64, 64) for pwm in range(-255, 256)]
    cases += [(rng.randint(1, 255), rng.randint(-64, 63), rng.randint(-255, 255)) for _ in range(20000)]
    harness = HEAD.replace('#include "bvq_policy.h"\n', '#include "bvq_policy.h"\n#undef BVQ_WHEEL_K\n'
                           'static int16_t bvq_k;\n#define BVQ_WHEEL_K bvq_k\n') + '#include "bvq_wheel_dir.h"\n' + main(
        "int k, w, pwm;", 'scanf("%d %d %d", &k, &w, &pwm) == 3',
        'bvq_k = (int16_t)k;\n    printf("%d\\n", bvq_wheel_lag((int8_t)w, (int16_t)pwm));')
    got = run_c(d, harness, [f"{k} {w} {pwm}" for k, w, pwm in cases], plant)
    return sum(g != [wheel_dir.lag(k, w, pwm)] for g, (k, w, pwm) in zip(got, cases)) + abs(len(got) - len(cases))


def test_wheel_dir_stage_is_its_twin(tmp_path):
    assert wheel_dir_check(tmp_path) == 0


def test_wheel_dir_stage_check_sees_a_planted_bug(tmp_path):
    assert wheel_dir_check(tmp_path, ("bvq_wheel_dir.h", "if (e > 0) {", "if (e > 1) {")) > 0
    assert wheel_dir_check(tmp_path / "f", ("bvq_wheel_dir.h", "(int8_t)(x >> 8)", "(int8_t)(x / 256)")) > 0
