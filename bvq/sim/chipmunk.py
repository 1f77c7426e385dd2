"""pymunk's cffi bindings for the simulator's per-tick calls (:mod:`bvq.sim.world`,
:mod:`bvq.sim.sampling`): the same C functions pymunk's Python wrappers call, without the
wrappers. ``HAVE_CFFI`` is False on a pymunk build without them; the callers then use the
public API (the trajectory is byte-identical either way, tests/sim)."""

from __future__ import annotations

try:
    from pymunk._chipmunk import ffi, lib

    HAVE_CFFI = all(
        hasattr(lib, f)
        for f in (
            "cpSpaceStep",
            "cpSpaceSegmentQueryFirst",
            "cpBodySetVelocity",
            "cpBodySetAngularVelocity",
            "cpBodyGetPosition",
            "cpBodyGetAngle",
        )
    )
except ImportError:  # pragma: no cover - other pymunk builds fall back to the public API
    ffi = lib = None
    HAVE_CFFI = False
