"""Policy files that pass the checksum but carry bad content (re-signed after an edit): every
command refuses them at load with one line, and the int8 quantizer takes any finite table."""

from __future__ import annotations

import hashlib
import json
import random

import pytest
from click.testing import CliRunner
from helpers import one_line_error

from bvq.boards import target_of
from bvq.cli import main
from bvq.codegen.core import reflex_mul
from bvq.codegen.export import render_files
from bvq.errors import BvqError
from bvq.pipeline import policy as pf
from bvq.pipeline.actions import Reflex, round_half_away
from bvq.pipeline.quantize import quantize, quantize_row
from bvq.pipeline.spec import build_pipeline


def _valid() -> pf.Policy:
    """Shaped like a trained hybrid: wide encoder, veer actions, BV reflex, 20 ms tick."""
    rng = random.Random(0)
    return pf.Policy(q=[[rng.uniform(-5, 5) for _ in range(4)] for _ in range(40)], encoder="wide",
                     actions="veer", reflex=Reflex(3.0, 600), variant="hybrid-careful",
                     config={"scenario": "static", "sim": {"dt_s": 0.02}}, training={"decision_ticks": 1})


def _resigned(tmp_path, mutate) -> str:
    """A valid policy with one field changed and the checksum recomputed over the new body."""
    body = json.loads(pf.dumps(_valid()))
    body.pop("sha256")
    mutate(body)
    body["sha256"] = hashlib.sha256(json.dumps(body, sort_keys=True, separators=(",", ":")).encode()).hexdigest()
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(body))
    return str(path)


def _set(*keys_and_value):
    *keys, value = keys_and_value

    def mutate(body):
        for k in keys[:-1]:
            body = body[k]
        body[keys[-1]] = value
    return mutate


def _export_error(tmp_path, path, *args) -> str:
    out = tmp_path / "out"
    res = CliRunner().invoke(main, ["export", "--target", "c-header", "--policy", path, "-o", str(out), *args])
    line = one_line_error(res)
    assert not out.exists()
    return line


@pytest.mark.parametrize("ticks", ["x", None, [1], 2.5, 1.9, True, 0, -1])
def test_decision_ticks_must_be_a_positive_int(tmp_path, ticks):
    path = _resigned(tmp_path, _set("training", "decision_ticks", ticks))
    assert "training.decision_ticks" in _export_error(tmp_path, path)
    res = CliRunner().invoke(main, ["hil", "--port", "/dev/bvq-no-such-port", "--policy", path])
    assert "training.decision_ticks" in one_line_error(res)  # not the missing port


def test_a_period_policy_still_loads(tmp_path):
    assert pf.load(_resigned(tmp_path, _set("training", "decision_ticks", 5))).decision_ticks == 5


@pytest.mark.parametrize("mutate,needle", [
    (_set("q", 0, 0, 10**400), "state 0, action 0 is not a finite number"),
    (_set("config", "sim", "dt_s", 10**400), "config.sim.dt_s"),
    (_set("config", "sim", "dt_s", "0.02"), "config.sim.dt_s '0.02'"),
    (_set("config", "sim", "dt_s", True), "config.sim.dt_s True"),
    (_set("config", "sim", "dt_s", 0), "config.sim.dt_s 0 is not a positive"),
    (_set("config", "sim", "dt_s", -0.02), "config.sim.dt_s -0.02"),
    (_set("config", "sim", "x"), "config.sim is not a JSON object"),
    (_set("config", [1]), "config is not a JSON object"),
    (_set("config", None), "config is not a JSON object"),
    (_set("training", [1]), "training is not a JSON object"),
])
def test_huge_numbers_and_bad_tick_settings(tmp_path, mutate, needle):
    assert needle in _export_error(tmp_path, _resigned(tmp_path, mutate))


def test_a_bad_tick_is_refused_by_evaluate_too(tmp_path):
    """It used to be skipped silently, so the table ran at a tick it was not trained at."""
    path = _resigned(tmp_path, _set("config", "sim", "dt_s", "0.01"))
    res = CliRunner().invoke(main, ["evaluate", "--policy", path, "--trials", "2"])
    assert "config.sim.dt_s" in one_line_error(res)


@pytest.mark.parametrize("field,value", [("encoder", ["wide"]), ("actions", {"veer": 1}), ("variant", 5),
                                         ("variant", None), ("variant", 'x"*/\n#error\n')])
def test_names_must_be_plain_strings(tmp_path, field, value):
    assert "is not a name" in _export_error(tmp_path, _resigned(tmp_path, _set(field, value)))


def test_a_variant_cannot_inject_c_from_memory_either():
    p = _valid()
    p.variant = "x */\n#error\n"
    with pytest.raises(BvqError, match="is not a name"):
        render_files(p, "c-header")


@pytest.mark.parametrize("row", [[1e308, -1e308, 0.0, 0.0], [5e-324, 0.0, -5e-324, 0.0], [-1e6] * 4])
def test_extreme_finite_tables_export(tmp_path, row):
    path = _resigned(tmp_path, _set("q", [row] * 40))
    res = CliRunner().invoke(main, ["export", "--target", "c-header", "--policy", path, "-o", str(tmp_path / "o")])
    assert res.exit_code == 0, res.output + res.stderr
    assert "Traceback" not in res.output + res.stderr
    assert (tmp_path / "o" / "bvq_policy.c").is_file()


def test_quantizer_keeps_the_argmax_of_any_finite_row():
    assert quantize_row([1e308, -1e308, 0.0, 0.0])[0] == (0, -127, -64, -64)
    assert quantize_row([0.0, 5e-324, -5e-324, 0.0])[0] == (-64, 0, -127, -64)
    assert quantize_row([5e-324] * 4) == ((0, 0, 0, 0), 1.0)
    assert quantize([[10**300, -(10**300), 0, 0]]).changed == ()  # integers too


def test_normal_rows_quantize_exactly_as_the_rule_says():
    rng = random.Random(1)
    q = [[rng.uniform(-50, 50) for _ in range(6)] for _ in range(200)]
    for row, row8, scale in zip(q, quantize(q).q8, quantize(q).scales):
        top, low = max(row), min(row)
        assert scale == 127.0 / (top - low)
        assert row8 == tuple(max(-127, min(0, round_half_away((v - top) * scale))) for v in row)


@pytest.mark.parametrize("reflex,needle", [
    ({"gain": -3, "range_mm": -600}, "range_mm -600"),
    ({"gain": 1e300, "range_mm": 600}, "gain 1e+300"),
    ({"gain": 3.0, "range_mm": 10**400}, "range_mm 1000"),
    ({"gain": 3.0, "range_mm": 65536}, "range_mm 65536"),
    ({"gain": 3.0, "range_mm": 600.7}, "range_mm 600.7"),
    ({"gain": "abc", "range_mm": 600}, "gain 'abc'"),
    ({"gain": True, "range_mm": 600}, "gain True"),
    ({"gain": 3.0}, "reflex is not null or"),
    ("x", "reflex is not null or"),
])
def test_reflex_must_fit_the_c_core(tmp_path, reflex, needle):
    line = _export_error(tmp_path, _resigned(tmp_path, _set("reflex", reflex)))
    assert needle in line and len(line) < 200


def test_a_negative_gain_reflex_is_still_supported(tmp_path):
    """The C core has a signed 32-bit product for it (an excitatory "lover" reflex)."""
    p = pf.load(_resigned(tmp_path, _set("reflex", {"gain": -100.0, "range_mm": 65535})))
    assert reflex_mul(p.pipeline(target_of("stm32f103"))) == "s32"


def test_the_c_core_refuses_a_reflex_product_over_32_bits():
    with pytest.raises(BvqError, match="32-bit product"):
        reflex_mul(build_pipeline("wide", "veer", Reflex(-1e4, 65535), target=target_of("stm32f103")))


@pytest.mark.parametrize("fqbn", ['a"b\nc: [x', "arduino:avr", "arduino:avr:mega:cpu atmega2560"])
def test_fqbn_is_checked_before_sketch_yaml_is_written(tmp_path, fqbn):
    pf.save(_valid(), tmp_path / "p.json")
    out = tmp_path / "out"
    res = CliRunner().invoke(main, ["export", "--target", "arduino-mega", "--policy", str(tmp_path / "p.json"),
                                    "-o", str(out), "--fqbn", fqbn])
    assert "--fqbn" in one_line_error(res)
    assert not out.exists()


@pytest.mark.parametrize("mutate,needle", [
    (_set("reflex", "gain", float("nan")), "field reflex.gain has a non-finite value"),
    (_set("config", "sim", "dt_s", float("nan")), "field config.sim.dt_s has a non-finite value"),
    (_set("q", 3, 1, float("inf")), "field q[3][1] has a non-finite value"),
    (_set("version", True), "version True"),
    (_set("version", 1.0), "version 1.0"),
    (_set("config", "deep", json.loads("[" * 200 + "]" * 200)), "nests deeper than"),
])
def test_non_finite_values_name_their_field_and_version_is_the_int_1(tmp_path, mutate, needle):
    assert needle in _export_error(tmp_path, _resigned(tmp_path, mutate))


def test_numbers_python_cannot_read_are_one_line_errors(tmp_path):
    (tmp_path / "a.json").write_text('{"format": "bvq-policy", "version": 1, "q": ' + "9" * 5000 + "}")
    (tmp_path / "b.json").write_text('{"x": ' + "[" * 5000 + "]" * 5000 + "}")
    for name in ("a.json", "b.json"):
        assert "not a policy file" in _export_error(tmp_path, str(tmp_path / name))


def test_the_valid_policy_round_trips(tmp_path):
    pf.save(_valid(), tmp_path / "p.json")
    p = pf.load(tmp_path / "p.json")
    assert p.tick_s == 0.02 and p.decision_ticks == 1 and p.reflex == Reflex(3.0, 600)
