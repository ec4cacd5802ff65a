"""The CDPR model in plain Python (no rclpy), in layers: mechanics, control, simulation, study.

Each layer imports only the layers before it (``tests/test_layers.py``).
"""
