"""Firmware in the loop: the simulator's sensors go to a board (or simavr/QEMU) over serial,
the board's decisions come back and drive the simulated robot.

Modules: :mod:`controller` (the HIL controller and the tick-for-tick comparison),
:mod:`simavr` (running the sketch on a pty), :mod:`qemu` (running the STM32 image with USART1
on a pty). Building the firmware and the pty harness is :mod:`bvq.verify`'s job.
"""
