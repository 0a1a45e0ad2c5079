# The closed loop through a raw accelerometer stream (docs/measurement.md): the sim stands in
# for the sensor and the drive, feeder_accelerometer_node demodulates, the controller hears
# only it. Start, each in its own shell (namespace /line1/feeder_a, all on sim time):
#   feeder_model_node --ros-args -r __ns:=/line1/feeder_a --params-file config/bfv.yaml \
#       -p use_sim_time:=true
#   feeder_controller_node --ros-args -r __ns:=/line1/feeder_a \
#       --params-file config/controller_example.yaml -p use_sim_time:=true
#   feeder_accelerometer_node --ros-args -r __ns:=/line1/feeder_a \
#       --params-file config/raw_stream_example.yaml -p use_sim_time:=true
#   feeder_sim_node --ros-args -r __ns:=/line1/feeder_a --params-file config/bfv.yaml \
#       --params-file config/raw_stream_example.yaml \
#       -r measurement/bowl_acceleration:=simulation/lockin/bowl_acceleration \
#       -r measurement/bowl_phase:=simulation/lockin/bowl_phase
# (the remaps move the sim's own lock-in out of the controller's way, for comparison).
/**/feeder_sim_node:
  ros__parameters:
    measurement_rate: 100.0     # Hz, ticks (and lock-in outputs) per second of feeder time
    parts_mass_rate: 0.05       # kg/s: the bowl empties at this rate ...
    parts_mass_min: 1.0         # kg: ... down to this
    real_time_factor: 2.0       # asked; lockstep slows it on a busy machine
    publish_clock: true         # /clock: run the other nodes with use_sim_time
    publish_raw: true           # sensor/bowl_imu (sensor_msgs/Imu) and drive/sync
    raw_rate: 2000.0            # Hz, one message a sample
    raw_noise: 0.2              # m/s^2 on each sample
    raw_drop_fraction: 0.0      # fraction of the samples not sent (seeded)
    raw_jitter_s: 0.0           # s peak to peak: stamps off by up to half of it
    raw_max_lag_s: 0.1          # s of feeder time ahead of the accelerometer node at most
/**/feeder_accelerometer_node:
  ros__parameters:
    vertical_axis: z            # linear_acceleration axes of the sim's Imu
    tangential_axis: "y"        # quoted: a bare y is a YAML boolean
    measurement_rate: 100.0     # Hz, outputs per second of the samples' stamps
    lockin_periods: 5           # drive periods in the lock-in window
    stale_after_s: 0.25         # > raw_max_lag_s: the lockstep's backlog is not a gap
    nominal_rate: 2000.0        # Hz, the sensor's rate: drops are counted against it
