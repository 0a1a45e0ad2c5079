# feeder_sim_node: a virtual feeder for the BFV (its feeder comes from config/bfv.yaml, the
# prediction node's file). Start:
#   feeder_sim_node --ros-args -r __ns:=/line1/feeder_a --params-file config/bfv.yaml \
#       --params-file config/sim_example.yaml
/**/feeder_sim_node:
  ros__parameters:
    measurement_rate: 100.0     # Hz, lock-in outputs per second
    sensor_noise: 0.1           # m/s^2, standard deviation on the measured amplitudes
    parts_mass_rate: 0.05       # kg/s: the bowl empties at this rate ...
    parts_mass_min: 1.0         # kg: ... down to this
    waveform: sine              # sine | half_wave | full_wave (as in `simulate`)
    real_time_factor: 10.0      # feeder seconds per wall second
    publish_clock: true         # publish /clock: run the other nodes with use_sim_time
