"""The generated C header against the Python codec: same bytes for many random frames, its
receiver decodes what Python encodes (garbage in between), and it compiles warning-free on
every target compiler."""

from __future__ import annotations

import random
import subprocess

import pytest
from toolchain import require

from bvq.codegen.telemetry import render_telemetry_header
from bvq.telemetry import codec
from bvq.telemetry.fields import MESSAGES

N = 300  # random frames per message type

FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion", "-Wshadow"]


def _c_literal(m, v):
    return "{" + ", ".join(str(v[f.name]) for f in m.fields) + "}"


def _program(cases, stream: bytes) -> str:
    out = ['#include <stdio.h>', '#include "bvq_telemetry.h"', ""]
    body = []
    for m, vals in cases:
        if m.fields:
            out.append(f"static const bvq_tlm_{m.name}_t v_{m.name}[{len(vals)}] = {{")
            out += ["    " + _c_literal(m, v) + "," for v in vals]
            out.append("};")
            call = f"bvq_tlm_encode_{m.name}(&v_{m.name}[i], buf)"
        else:
            call = f"bvq_tlm_encode_{m.name}(buf)"
        body.append(
            f"    for (i = 0; i < {len(vals)}; i++) {{ n = {call}; printf(\"E {m.name} \");"
            " for (k = 0; k < n; k++) printf(\"%02x\", buf[k]); printf(\"\\n\"); }"
        )
    out.append("static const uint8_t stream[] = {" + ",".join(str(b) for b in stream) + "};")
    dec = []
    for m in MESSAGES:
        if not m.fields:
            dec.append(f'        case BVQ_TLM_TYPE_{m.name.upper()}: printf("D {m.name}\\n"); break;')
            continue
        fmt = " ".join("%ld" for _ in m.fields)
        args = ", ".join(f"(long)x.{f.name}" for f in m.fields)
        dec.append(
            f"        case BVQ_TLM_TYPE_{m.name.upper()}: {{ bvq_tlm_{m.name}_t x; bvq_tlm_decode_{m.name}(rx.raw, &x);"
            f' printf("D {m.name} {fmt}\\n", {args}); break; }}'
        )
    out += [
        "int main(void)",
        "{",
        "    uint8_t buf[BVQ_TLM_MAX_FRAME];",
        "    uint8_t n, k;",
        "    unsigned i;",
        "    bvq_tlm_rx_t rx;",
        *body,
        "    bvq_tlm_rx_init(&rx);",
        "    for (i = 0; i < sizeof stream; i++) {",
        "        switch (bvq_tlm_rx_push(&rx, stream[i])) {",
        *dec,
        "        default: break;",
        "        }",
        "    }",
        '    printf("X %u\\n", (unsigned)rx.errors);',
        "    return 0;",
        "}",
    ]
    return "\n".join(out) + "\n"


@pytest.mark.toolchain
def test_c_encoder_and_receiver_match_python(tmp_path):
    require("gcc")
    rng = random.Random(20240611)
    cases = [(m, [{f.name: rng.randint(f.lo, f.hi) for f in m.fields} for _ in range(N)]) for m in MESSAGES]
    stream = bytearray(b"\xff\xfegarbage")
    sent, garbage = [], 1
    for m, vals in cases:
        for v in vals[:60]:
            stream += codec.encode(m, v)
            sent.append((m.name, v))
            if rng.random() < 0.1:
                stream += bytes(rng.randrange(1, 256) for _ in range(rng.randint(1, 40))) + b"\x00"
                garbage += 1
    (tmp_path / "bvq_telemetry.h").write_text(render_telemetry_header())
    (tmp_path / "t.c").write_text(_program(cases, bytes(stream)))
    subprocess.run(["gcc", *FLAGS, "-O2", "-o", str(tmp_path / "t"), str(tmp_path / "t.c")], check=True)
    lines = subprocess.run([str(tmp_path / "t")], check=True, capture_output=True, text=True).stdout.splitlines()

    want_e = [f"E {m.name} " + codec.encode(m, v).hex() for m, vals in cases for v in vals]
    assert [ln for ln in lines if ln.startswith("E ")] == want_e

    want_d = []
    for name, v in sent:
        m = next(x for x in MESSAGES if x.name == name)
        want_d.append(" ".join(["D", name, *(str(v[f.name]) for f in m.fields)]))
    assert [ln for ln in lines if ln.startswith("D ")] == want_d
    errors = int(lines[-1].split()[1])
    assert 1 <= errors <= garbage  # garbage counted (a random chunk may be empty-free noise only)


@pytest.mark.toolchain
@pytest.mark.parametrize(
    "cc,extra",
    [
        ("gcc", ["-std=c99"]),
        ("g++", ["-x", "c++", "-std=c++11"]),
        ("avr-gcc", ["-std=c99", "-mmcu=atmega2560", "-Os"]),
        ("avr-g++", ["-x", "c++", "-mmcu=atmega2560", "-Os"]),
        ("arm-none-eabi-gcc", ["-std=c99", "-mcpu=cortex-m3", "-mthumb", "-Os"]),
    ],
)
def test_header_compiles_clean(tmp_path, cc, extra):
    require(cc)
    (tmp_path / "bvq_telemetry.h").write_text(render_telemetry_header())
    src = tmp_path / "u.c"
    src.write_text(
        '#include "bvq_telemetry.h"\n'
        "uint8_t use(const bvq_tlm_telemetry_t *t, uint8_t *out, bvq_tlm_rx_t *rx, uint8_t b);\n"
        "uint8_t use(const bvq_tlm_telemetry_t *t, uint8_t *out, bvq_tlm_rx_t *rx, uint8_t b)\n"
        "{ return (uint8_t)(bvq_tlm_encode_telemetry(t, out) + bvq_tlm_rx_push(rx, b)); }\n"
    )
    flags = [f for f in FLAGS if f != "-std=c99"]
    subprocess.run([cc, *extra, *flags, "-c", str(src), "-o", str(tmp_path / "u.o")], check=True, cwd=tmp_path)
