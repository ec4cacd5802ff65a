"""Shared rclpy plumbing of the CDPR nodes: QoS, parameters, conversions, status, hot path."""
