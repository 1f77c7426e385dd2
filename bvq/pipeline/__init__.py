"""The decision pipeline: defined once, in integer arithmetic, used by the simulator, the
reference, the code generator and the verifier.

    ADC (L, R) --LUT--> mm --bins--> distance bin ┐
    bearing (uint16 binary angle) --bins--> bin   ┴-> state -> argmax Q -> action -> PWM duty

Layers here import nothing from the rest of bvq except :mod:`bvq.errors`.
"""
