"""Files: params files as rcl reads them, presets, and ROS 2 bags (MCAP)."""
