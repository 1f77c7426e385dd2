"""The AVR-only code paths of the odometry and trig stages, exhaustively, in simavr.

On an AVR with a hardware multiplier the odometry's 16 x 16 products are inline assembly
(``bvq_muls16`` in bvq_odometry.h) and the sine reads both knots in one flash walk; host gcc
(tests/codegen/test_stages.py) never runs either. Here the generated core itself (its
``bvq_policy.c``, included whole so its static functions are in reach) runs on each simavr MCU of
the Arduino boards: every int16 ``a`` times a set of ``b`` (and every square) against gcc's own
product, ``bvq_sin_q14`` on all 65,536 angles and ``bvq_atan2`` on boundary and random pairs
against :mod:`bvq.pipeline.trig`.
"""

from __future__ import annotations

import random

import numpy as np
import pytest
from helpers import random_policy
from toolchain import require, require_file

from bvq.pipeline import trig
from bvq.verify import sketch, tools
from bvq.verify.bitexact import render_core

HARNESS = r"""
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>

#include "bvq_policy.c"

static uint16_t in16(void)
{
  uint8_t lo = GPIOR2;
  return (uint16_t)(lo | (uint16_t)GPIOR2 << 8);
}

static void out16(uint16_t v)
{
  GPIOR1 = (uint8_t)v;
  GPIOR1 = (uint8_t)(v >> 8);
}

/* every a times b (both orders; b = 0x5A5A: every a squared) against
 * gcc's product: how many differ */
static uint32_t muls_bad(int16_t b, uint8_t square)
{
  uint32_t bad = 0;
  uint16_t k = 0;
  do {
    volatile int16_t va = (int16_t)k, vb = square ? (int16_t)k : b;
    int16_t x = va, y = vb;
    if (bvq_muls16(x, y) != (int32_t)x * y) {
      bad++;
    }
    if (bvq_muls16(y, x) != (int32_t)x * y) {
      bad++;
    }
    k++;
  } while (k);
  return bad;
}

int main(void)
{
  uint8_t cmd;
  while ((cmd = GPIOR2) != 0) {
    if (cmd == 1 || cmd == 2) {
      uint32_t bad = muls_bad((int16_t)in16(), cmd == 2);
      out16((uint16_t)bad);
      out16((uint16_t)(bad >> 16));
    } else if (cmd == 3) {
      uint16_t k = 0;
      do {
        out16((uint16_t)bvq_sin_q14(k));
        k++;
      } while (k);
    } else {
      int16_t dy = (int16_t)in16();
      out16(bvq_atan2(dy, (int16_t)in16()));
    }
  }
  cli();
  sleep_enable();
  sleep_cpu();
  return 0;
}
"""

#: the second factors: signs, byte edges, the odometry's own constants, the int16 ends
FACTORS = [0, 1, -1, 2, -2, 127, 128, -128, -129, 255, 256, -256, 0x7F00, -0x0101, 12345, -23456,
           16384, -16384, 16538, 17969, 32767, -32767, -32768]
MCUS = sorted({b.emulator.mcu: b for b in sketch.sketch_boards()}.items())


def _pairs(n: int) -> list[tuple[int, int]]:
    """atan2 inputs: the axes, the diagonals and their neighbours, the clamped -32768, random."""
    rng = random.Random(3)
    edge = [0, 1, -1, 2, 255, 256, 4095, 4096, 32766, 32767, -32767, -32768]
    out = [(y, x) for y in edge for x in edge]
    for _ in range(2000):
        v = rng.randint(-32767, 32767)
        out += [(v, v), (v, -v), (v + 1 if v < 32767 else v, v), (v, v - 1 if v > -32767 else v)]
    return out + [(rng.randint(-32768, 32767), rng.randint(-32768, 32767)) for _ in range(n)]


def _run(tmp_path, board, plant=None):
    """(mismatched products per factor, the squares', every sine, the atan2 of each pair)."""
    core = render_core(random_policy(), board.name, tmp_path)
    if plant:
        f = core / "bvq_odometry.h"
        f.write_text(f.read_text().replace(*plant, 1))
    (core / "kernels.c").write_text(HARNESS)
    elf, cc = tmp_path / "kernels.elf", board.core_cc
    tools.run([cc.cc, *cc.flags, *tools.C_WARN, "-I", core, "-o", elf, core / "kernels.c"], what="kernel build")
    pairs = _pairs(20000)
    stream = b"".join(bytes([1]) + (b & 0xFFFF).to_bytes(2, "little") for b in FACTORS) + bytes([2, 0, 0, 3])
    stream += b"".join(bytes([4]) + (y & 0xFFFF).to_bytes(2, "little") + (x & 0xFFFF).to_bytes(2, "little")
                       for y, x in pairs) + b"\0"
    runner = tools.build_simavr_runner(tmp_path / "simavr_runner")
    fin, fout, fcyc = (tmp_path / n for n in ("k.in", "k.out", "k.cyc"))
    fin.write_bytes(stream)
    tools.run([runner, "core", board.emulator.mcu, elf, fin, fout, fcyc, *map(hex, board.emulator.gpior)],
              what="simavr run", timeout=600)
    out = np.frombuffer(fout.read_bytes(), dtype="<u2")
    k = 2 * (len(FACTORS) + 1)
    bad = out[:k:2].astype(np.int64) + (out[1:k:2].astype(np.int64) << 16)
    return bad, out[k:k + 65536].astype(np.int16), out[k + 65536:], pairs


@pytest.mark.toolchain
@pytest.mark.parametrize("mcu,board", MCUS, ids=[m for m, _ in MCUS])
def test_avr_products_sine_and_atan2_are_the_references(tmp_path, mcu, board):
    require("avr-gcc", "gcc")
    require_file("/usr/include/simavr/sim_avr.h", "libsimavr-dev")
    bad, sines, angles, pairs = _run(tmp_path, board)
    assert bad.tolist() == [0] * (len(FACTORS) + 1)
    assert sines.tolist() == list(trig.SIN_ALL)
    assert len(angles) == len(pairs)
    assert angles.tolist() == [trig.atan2_bam(y, x) for y, x in pairs]


@pytest.mark.toolchain
def test_avr_product_check_sees_a_planted_bug(tmp_path):
    """The product's first sign fix left out: the check must count wrong products."""
    require("avr-gcc", "gcc")
    require_file("/usr/include/simavr/sim_avr.h", "libsimavr-dev")
    bad, _, _, _ = _run(tmp_path, MCUS[0][1], ('"sbc %D0, %1\\n\\t"', '"nop\\n\\t"'))
    assert bad.sum() > 0
