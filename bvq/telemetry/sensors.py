"""A board's raw Sharp codes for a calibration: SENSORS_REQ out, SENSORS frames back
(docs/telemetry.md, "Calibration"), over a :class:`bvq.telemetry.link.Link`.

A floor-learning board's TELEMETRY carries the codes after its floor's correction; SENSORS carries
them as the ADC read them, on every board. A board that just reset (a Mega opening its port) misses
the first request, so it is sent again until frames come; a board that stops answering is
:class:`Silent`.
"""

from __future__ import annotations

import time
from typing import Callable

from bvq.errors import BvqError
from bvq.telemetry.codec import StreamDecoder, encode
from bvq.telemetry.link import Link

#: frames dropped after a request: the Sharp's ~38 ms update and the target's settling
SETTLE_FRAMES = 3
#: no SENSORS frame for this long once they flowed: the board is gone
SILENT_S = 1.5
#: before the first frame: the request again every this long, up to START_S in all
RESEND_S, START_S = 0.5, 5.0


class Silent(BvqError):
    """The board stopped sending SENSORS frames (or never started)."""


def read_codes(link: Link, frames: int, on_frame: Callable[[int], None] = lambda n: None,
               clock: Callable[[], float] = time.monotonic) -> list[tuple[int, int]]:
    """``frames`` (left, right) raw code pairs from the board's next ticks, after the settling ones;
    ``on_frame(n)`` after each kept one."""
    decoder = StreamDecoder()
    want = frames + SETTLE_FRAMES
    out: list[tuple[int, int]] = []
    seen, start = 0, clock()
    last = sent = -1.0
    while len(out) < frames:
        now = clock()
        if seen == 0 and now - sent >= RESEND_S:
            if now - start >= START_S:
                raise Silent(f"no SENSORS frame from {link.port} in {START_S:g} s: is it a bvq board (or "
                             "`bvq emulate`) with telemetry, and its firmware new enough to answer SENSORS_REQ?")
            link.write(encode("sensors_req", {"ticks": min(0xFFFF, 2 * want)}))  # room for skipped ones
            sent = now
        if seen and now - last > SILENT_S:
            raise Silent(f"{link.port} went silent after {len(out)} of {frames} frames")
        for pkt in decoder.feed(link.read()):
            if pkt.name != "sensors":
                continue
            seen, last = seen + 1, clock()
            if seen > SETTLE_FRAMES:
                out.append((pkt.values["adc_l"], pkt.values["adc_r"]))
                on_frame(len(out))
    if link.connected:
        link.write(encode("sensors_req", {"ticks": 0}))  # telemetry again at once, not after the request ran out
    return out
