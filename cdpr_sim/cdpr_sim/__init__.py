"""The elastic plant simulator node; it owns /clock in simulation."""
