"""The registry of feature kinds (bvq/pipeline/features.py): every kind an encoder uses is in it,
each digit stays below its size over its whole input domain, and the C digit names its input."""

import pytest

from bvq.errors import BvqError
from bvq.pipeline import features as ft
from bvq.pipeline.encoders import ENCODERS, FEATURE_KINDS, Feature, validate

#: one feature of each kind, as an encoder would hold it
SAMPLES = {"dmin": Feature("dmin", (100, 200)), "dleft": Feature("dleft", (150,)),
           "dright": Feature("dright", (50, 60, 70)), "bearing": Feature("bearing", sectors=16),
           "contact": Feature("contact"), "side": Feature("side"), "memory": Feature("memory", near_mm=600, hold=5)}


def test_every_kind_an_encoder_uses_is_registered_and_sampled():
    used = {f.kind for e in ENCODERS.values() for f in e.features}
    assert used <= set(ft.KINDS) == set(FEATURE_KINDS) == set(SAMPLES)


@pytest.mark.parametrize("kind", sorted(SAMPLES))
def test_each_digit_is_below_its_size_over_its_domain(kind):
    f, k = SAMPLES[kind], ft.KINDS[kind]
    digits = {k.digit(f, x) for x in range(k.domain(f, 1000))}
    assert digits == set(range(f.size))  # every digit is reached, none past the size


@pytest.mark.parametrize("kind", sorted(SAMPLES))
def test_each_source_reads_its_input(kind):
    """The scalar source picks what the C source names (mm_l = 10, mm_r = 20, bearing 30, flags 3)."""
    k = ft.KINDS[kind]
    got = k.source(ft.SCALAR, 10, 20, 30, 3)
    named = {"mm_l < mm_r ? mm_l : mm_r": 10, "mm_l": 10, "mm_r": 20, "bearing": 30, "flags": 3, "mm_r < mm_l": 0}
    assert got == named[k.c_source]
    assert k.c_source in ft.c_digit(kind, 4) and ("4" in ft.c_digit(kind, 4)) == bool(k.c_bins)


def test_each_kind_has_its_own_state_label_prefix():
    assert len({k.short for k in ft.KINDS.values()}) == len(ft.KINDS)


def test_an_unregistered_kind_is_refused():
    bad = ENCODERS["paper"].__class__("bad", (Feature("dmin", (100,)), Feature("colour")), "")
    with pytest.raises(BvqError, match="unknown feature kind 'colour'"):
        validate(bad)
