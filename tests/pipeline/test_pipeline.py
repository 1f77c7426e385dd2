"""The integer decision pipeline: sensor curve, LUT, bins at every boundary, argmax, duties."""

import math

import pytest

from bvq.boards import DEFAULT_BOARD, names, target_of
from bvq.errors import BvqError
from bvq.pipeline import reference as ref
from bvq.pipeline import sharp
from bvq.pipeline.actions import Reflex, round_half_away
from bvq.pipeline.encoders import Encoder, Feature, validate
from bvq.pipeline.spec import build_pipeline

T = target_of(DEFAULT_BOARD)


@pytest.mark.parametrize("cm,volts", list(zip(sharp.DATASHEET_CM, sharp.DATASHEET_V)))
def test_sensor_curve_hits_datasheet_table(cm, volts):
    assert sharp.voltage(cm) == pytest.approx(volts, abs=1e-9)
    assert sharp.far_branch_distance(volts) == pytest.approx(cm, rel=1e-9)


def test_sensor_curve_between_table_points_near_library_fit():
    # the common fit d = 27.728 V^-1.2045 agrees with our interpolation to a few percent
    for cm in (12.0, 17.5, 22.0, 35.0, 45.0, 65.0):
        fit = 27.728 * sharp.voltage(cm) ** -1.2045
        assert fit == pytest.approx(cm, rel=0.08)


def test_fold_back_makes_close_objects_read_far():
    assert sharp.voltage(sharp.PEAK_CM) == max(sharp.voltage(d / 10) for d in range(0, 1500))
    v3 = sharp.voltage(3.0)
    assert sharp.far_branch_distance(v3) > 10.0  # 3 cm reads as more than 10 cm


@pytest.mark.parametrize("name", names(lambda b: b.target))
def test_lut_monotone_and_close_to_inverse(name):
    p = build_pipeline(target=target_of(name))
    t = p.target
    assert len(p.lut) == 65 and all(a >= b for a, b in zip(p.lut, p.lut[1:]))
    worst = 0.0
    for code in range(t.adc_max + 1):
        mm = ref.adc_to_mm(p, code)
        assert 70 <= mm <= 800
        volts = code * t.vref_mv / (1 << t.adc_bits) / 1000
        exact = min(800.0, max(70.0, sharp.far_branch_distance(volts) * 10))
        if 100 <= exact <= 500:
            worst = max(worst, abs(mm - exact) / exact)
    assert worst < 0.05  # interpolated 65-entry LUT within 5% over the binned range


def test_distance_bins_at_every_boundary():
    edges = (100, 200, 300, 400)
    for k, e in enumerate(edges):
        assert ref.distance_bin(edges, e - 1) == k
        assert ref.distance_bin(edges, e) == k + 1
    assert ref.distance_bin(edges, 0) == 0 and ref.distance_bin(edges, 65535) == 4


def test_bearing_bins_at_every_boundary():
    for k in range(8):
        lo = (k * 8192 - 4096) & 0xFFFF
        hi = (k * 8192 + 4095) & 0xFFFF
        assert ref.bearing_bin(8, lo) == k
        assert ref.bearing_bin(8, hi) == k
        assert ref.bearing_bin(8, (lo - 1) & 0xFFFF) == (k - 1) % 8
    assert ref.bearing_bin(4, 0x2000) == 1 and ref.bearing_bin(4, 0x1FFF) == 0


def test_paper_state_layout():
    p = build_pipeline(target=T)
    assert p.n_states == 40 and p.n_actions == 4
    assert ref.encode(p, 150, 900, 8192, 0) == 1 * 8 + 1
    assert ref.encode(p, 900, 450, 0, 1) == 4 * 8 + 0  # contact flag ignored by the paper encoder
    pc = build_pipeline("paper-contact", target=T)
    assert ref.encode(pc, 900, 450, 0, 1) == 40 + 32


def test_argmax_ties_go_low():
    assert ref.argmax([0, 0, 0, 0]) == 0
    assert ref.argmax([1, 3, 3, 2]) == 1
    assert ref.argmax([-5, -7, -5, -6]) == 0


def test_duties_and_reflex():
    p = build_pipeline(target=T)
    assert p.duties == ((204, 204), (128, 204), (204, 128), (77, 204))
    assert round_half_away(-2.5) == -3 and round_half_away(2.5) == 3
    r = build_pipeline(reflex=Reflex(gain=2.0, range_mm=300), target=T)
    assert r.reflex_gain_q8 == round(2.0 * 255 * 256 / 1000)
    # obstacle at 100 mm on the left slows the right wheel only
    left, right = ref.duty(r, 0, 100, 800)
    assert left == 204 and right == 204 - ((r.reflex_gain_q8 * 200) >> 8)
    # saturates at -pwm_max
    assert ref.duty(build_pipeline(reflex=Reflex(gain=50.0, range_mm=400), target=T), 0, 70, 800)[1] == -255


def test_decide_end_to_end():
    p = build_pipeline(target=T)
    q = [[0.0] * 4 for _ in range(40)]
    q[4 * 8 + 0][2] = 1.0
    d = ref.decide(p, q, 0, 0, 0)
    assert d == ref.Decision(800, 800, 32, 2, 204, 128)


def test_invalid_encoders_refused():
    with pytest.raises(BvqError):
        validate(Encoder("x", (Feature("bearing", sectors=6),), ""))
    with pytest.raises(BvqError):
        validate(Encoder("x", (Feature("dmin", (200, 100)),), ""))
    with pytest.raises(BvqError):
        target_of("esp32")


def test_adc_code_truncates_and_clips():
    t = T
    assert t.adc_code(0.0) == 0 and t.adc_code(-1) == 0
    assert t.adc_code(5.0) == 1023 and t.adc_code(2.5) == 512
    assert t.adc_code(2.5 - 1e-6) == 511
    assert not math.isnan(sharp.voltage(1e9))
