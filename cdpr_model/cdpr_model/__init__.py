"""The CDPR model in plain Python (no rclpy): mechanics, control, simulation, supervision, study."""
