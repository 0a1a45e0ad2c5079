# feeder_controller_node: the reference controller for the BFV. It finds the model through
# NS/feeder_model_node. Start:
#   feeder_controller_node --ros-args -r __ns:=/line1/feeder_a \
#       --params-file config/controller_example.yaml -p use_sim_time:=true
/**/feeder_controller_node:
  ros__parameters:
    target_bowl_acceleration: 10.0  # m/s^2, vertical, zero-to-peak
    frequency_band: [45.0, 56.0]    # Hz
    max_force: 400.0                # N, one magnet
    search_force: 20.0              # N, during the resonance search
    resonance_offset: 0.02          # run 2 % below the resonance
    soft_start_s: 3.0               # s
    estimate_load: true             # estimate the parts mass, keep the prediction node in step
    # Faults (docs/controller_faults.md)
    loss_timeout_s: 0.5             # s without a measurement before "lost", on the node's
                                    # clock: the feeder's time (/clock) with use_sim_time
    clock_timeout_s: 2.0            # s of wall time the node's clock may stand still
    model_timeout_s: 10.0           # s of wall time waiting for feeder_model_node: WARN
    max_searches: 3                 # implausible searches in a row: no-resonance, drive off
    max_relative_noise: 0.05        # sensor noise / amplitude above this: WARN, loops held
    estimate_max_error: 0.25        # kg: less certain load estimates are not sent
