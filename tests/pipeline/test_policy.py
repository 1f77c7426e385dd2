"""Policy file round trip, checksum, and every way a file can be bad."""

import json

import pytest

from bvq.errors import BvqError
from bvq.pipeline import policy as pf
from bvq.pipeline.quantize import quantize


def _policy():
    q = [[(s * 4 + a) % 7 - 3.0 + 0.25 * a for a in range(4)] for s in range(40)]
    return pf.Policy(q=q, config={"seed": 1}, training={"episodes": 3})


def test_round_trip_and_bytes_stable(tmp_path):
    p = _policy()
    pf.save(p, tmp_path / "p.json")
    again = pf.load(tmp_path / "p.json")
    assert again.q == p.q and again.config == p.config
    pf.save(again, tmp_path / "q.json")
    assert (tmp_path / "p.json").read_bytes() == (tmp_path / "q.json").read_bytes()


@pytest.mark.parametrize(
    "mangle,msg",
    [
        (lambda t: t[: len(t) // 2], "corrupt or truncated"),
        (lambda t: t.replace('"version": 2', '"version": 9'), "version 9"),
        (lambda t: t.replace('"format": "bvq-policy"', '"format": "other"'), "not a bvq policy"),
        (lambda t: t.replace("-3.0", "-2.0", 1), "checksum mismatch"),
        (lambda t: t.replace("-3.0", "NaN", 1), "non-finite"),
        (lambda t: "[1, 2]", "not a bvq policy"),
    ],
)
def test_bad_files_give_one_clear_error(tmp_path, mangle, msg):
    path = tmp_path / "p.json"
    pf.save(_policy(), path)
    path.write_text(mangle(path.read_text()))
    with pytest.raises(BvqError, match=msg):
        pf.load(path)


def test_wrong_shape_refused_even_with_valid_checksum(tmp_path):
    p = _policy()
    p.q = p.q[:39]
    with pytest.raises(BvqError, match="40x4"):
        pf.save(p, tmp_path / "x.json")
    assert not (tmp_path / "x.json").exists()
    body = json.loads(pf.dumps(_policy()))
    body.pop("sha256")
    body["q"] = body["q"][:39]
    body["sha256"] = pf._digest(body)
    (tmp_path / "y.json").write_text(json.dumps(body))
    with pytest.raises(BvqError, match="40x4"):
        pf.load(tmp_path / "y.json")


def test_missing_file():
    with pytest.raises(BvqError, match="no such policy file"):
        pf.load("/nonexistent/p.json")


def test_quantize_per_row_advantages():
    q = [[1.0, -2.0, 0.5, 0.0], [0.0, 0.0, 0.0, 0.0], [-1.300, -1.299, -1.35, -1.40]]
    r = quantize(q)
    assert r.scales[0] == pytest.approx(127 / 3) and r.offsets[0] == 1.0
    assert r.q8[0] == (0, -127, -21, -42)  # -0.5 * 42.33 = -21.17, -1 * 42.33 = -42.33
    assert r.q8[1] == (0, 0, 0, 0) and r.scales[1] == 1.0 and 1 in r.float_ties
    # a row far from 0 with a gap of 0.001 keeps its argmax (a global scale would tie it)
    assert r.q8[2] == (-1, 0, -64, -127) and r.changed == ()
    assert r.agreement == 1.0


def test_quantize_reports_a_changed_argmax():
    # gap 1e-4 of a spread of 1.0 is under half an int8 step: both round to 0, lowest index wins
    r = quantize([[0.0, 1e-4, -1.0, -1.0]])
    assert r.q8[0][:2] == (0, 0) and r.changed == (0,)
    assert r.agreement == 0.0
