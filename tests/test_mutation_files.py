"""The file modules (feeder_model.files) against the formats' own rules: the YAML 1.1/1.2 spec as
rcl reads parameters files, the ROS 2 parameters file layout, the measured file calibrate reads.
Written for the survivors of scripts/mutation.sh (issue 25); each test names the bug it catches."""
