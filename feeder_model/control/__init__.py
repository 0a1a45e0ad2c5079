"""Closed-loop control without ROS: the lock-in, the virtual feeder, the reference controller."""
