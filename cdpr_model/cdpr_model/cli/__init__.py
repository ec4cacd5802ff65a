"""Command-line tools of the core library (no ROS)."""
