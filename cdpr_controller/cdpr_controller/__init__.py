"""The PID torque loop node (Eq. 6-8) and its supervisor wiring."""
