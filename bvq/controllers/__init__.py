"""Controllers behind one interface: classical BV, Q-BV, wall following, A*, potential fields, DWA;
:mod:`episode` drives any of them through one seeded episode."""
