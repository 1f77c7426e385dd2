"""experiments/geometries/: the shipped robot with only its Sharps moved, so the geometry study
compares sensing geometries and nothing else."""

from pathlib import Path

import pytest

from bvq.robot import DEFAULT, load
from bvq.settings import to_dict

GEOMETRIES = sorted((Path(__file__).resolve().parents[2] / "experiments" / "geometries").glob("*.toml"))


def test_the_study_has_rays_and_cones():
    names = [f.stem for f in GEOMETRIES]
    assert {"ray-15", "ray-30", "ray-45", "ray-60", "cone-15", "cone-30"} <= set(names)


@pytest.mark.parametrize("path", GEOMETRIES, ids=lambda p: p.stem)
def test_a_geometry_is_the_shipped_robot_with_its_sensors_moved(path):
    beam, angle = path.stem.split("-")
    got, shipped = to_dict(load(path)), to_dict(DEFAULT)
    assert got["name"] == f"geometry-{path.stem}"
    s = got["sensors"]
    assert s["beam"] == beam and s["cone_deg"] == shipped["sensors"]["cone_deg"]
    assert s["left"] == {**shipped["sensors"]["left"], "mount_deg": float(angle), "look_deg": float(angle)}
    assert s["right"] == {**shipped["sensors"]["right"], "mount_deg": -float(angle), "look_deg": -float(angle)}
    assert {k: v for k, v in got.items() if k not in ("name", "sensors")} == \
        {k: v for k, v in shipped.items() if k not in ("name", "sensors")}
