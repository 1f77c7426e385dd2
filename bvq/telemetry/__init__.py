"""Serial telemetry and hardware-in-the-loop protocol: one field description, a Python codec,
and the C encoder/decoder generated from the same description (``firmware_templates/bvq_telemetry.h.j2``).

Modules: :mod:`fields` (the description), :mod:`crc` (CRC-16/CCITT-FALSE), :mod:`cobs`
(byte stuffing), :mod:`codec` (frames and the streaming decoder). The C header is rendered by
:mod:`bvq.codegen.telemetry`.
"""
