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
