"""Firmware in the loop: the simulator's sensors go to a board (or simavr/QEMU) over serial,
the board's decisions come back and drive the simulated robot.

Modules: :mod:`controller` (the HIL controller and the tick-for-tick comparison), :mod:`episode`
and :mod:`learning` (``bvq hil``'s runs), :mod:`pull` (an online board's table), :mod:`emulate`
(``bvq emulate``). Building the firmware and running it in an emulator on a pty is the board's
runner's job (:mod:`bvq.verify.runners`).
"""
