"""Firmware in the loop: the simulator's sensors go to a board (or simavr/QEMU) over serial,
the board's decisions come back and drive the simulated robot.

Modules: :mod:`controller` (the HIL controller and the tick-for-tick comparison),
:mod:`build` (building the Mega sketch and the simavr pty harness), :mod:`simavr`
(running the sketch on a pty).
"""
