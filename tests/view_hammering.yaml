# A line for the live view's hammering test (tests/test_view_server.py): one voltage-driven
# feeder (the BFV with its coils, on a half-wave supply) whose controller is set up to hammer:
# a hammering margin of 1 um (practically none: the default is 10 % of the air gap), a target
# of 80 m/s^2 far beyond what the air gap allows, and its limits opened (max_voltage 800 V on a
# 325 V feeder, max_force 5 kN). The gap limit keeps the model's *steady* least gap 1 um off
# the stop, which any transient crosses: the armature first strikes its stop at 3.41 s of
# line time, as the drive nears the gap limit (~500 V) in the soft start, and on and off after
# (ERROR "armature strikes its stop" / "hammering: at ... V").
# Its own file, not tests/view_faults.yaml: the coils' live supply and the controller's
# steady-state checks cost 0.34 CPU s per line second, six times the two faults feeders
# together (0.054 CPU s).
/faults/hammering/feeder_model_node:
  ros__parameters:
    architecture: vertical
    base_mass: 39.0
    bowl_mass: 24.0
    parts_mass: 5.1
    base_inertia: 0.62
    bowl_inertia: 0.75
    spring_stiffness: 350000.0
    spring_count: 4
    spring_radius: 0.1605
    spring_angle_deg: 105.0
    spring_twist_deg: 6.0
    mount_count: 3
    mount_radius: 0.155
    mount_stiffness_vertical: 180000.0
    mount_stiffness_horizontal: 50000.0
    magnet_count: 2
    magnet_force: 325.0
    modal_damping: [0.046, 0.048, 0.013]
    track_radius: 0.1605
    track_angle_deg: 3.0
    friction_coefficient: 0.4
    static_friction_coefficient: 0.5
    restitution: 0.2
    part_pitch: 0.025
    coil_turns: 800
    coil_resistance: 18.0
    pole_area: 0.003756
    air_gap: 0.0015
    iron_path_length: 0.25
    iron_relative_permeability: 2000.0
    saturation_flux_density: 1.5
    supply_voltage: 325.3
    frame_id: faults_hammering

/faults/hammering/feeder_sim_node:
  ros__parameters:
    drive_input: voltage
    waveform: half_wave
    measurement_rate: 50.0
    sample_rate: 1000.0
    raw_rate: 1000.0

/faults/hammering/feeder_controller_node:
  ros__parameters:
    output: voltage
    target_bowl_acceleration: 80.0
    max_voltage: 800.0
    max_force: 5000.0
    hammering_margin: 0.000001
    frequency_band: [50.5, 53.5]
    search_rate: 3.0
    soft_start_s: 0.5
