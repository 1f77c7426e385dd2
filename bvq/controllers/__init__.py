"""Controllers behind one interface: classical BV, Q-BV, wall following, A*, potential fields, DWA."""
