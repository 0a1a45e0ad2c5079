# A line of feeders for feeder_line (one process) or one feeder_model_node per section:
#   feeder_line --ros-args --params-file config/line_example.yaml
# One section per feeder, keyed by the node's full name /<namespace>/feeder_model_node; each
# feeder serves its topics in its namespace (/line1/feeder_a/drive/frequency, ...).
# Values from the BFV and BFT presets (config/bfv.yaml, config/bft.yaml: units and sources there).

# BFV as in the paper (Tables 1-3)
/line1/feeder_a/feeder_model_node:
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
    frame_id: line1_feeder_a
    publish_rate: 0.0

# BFT as in the paper (Tables 1-3)
/line1/feeder_b/feeder_model_node:
  ros__parameters:
    architecture: tangential
    base_mass: 104.0
    bowl_mass: 28.0
    parts_mass: 3.6
    base_inertia: 2.15
    bowl_inertia: 0.70
    spring_stiffness: 566000.0
    spring_count: 3
    spring_radius: 0.188
    spring_angle_deg: 75.0
    spring_twist_deg: 4.0
    mount_count: 3
    mount_radius: 0.165
    mount_stiffness_vertical: 180000.0
    mount_stiffness_horizontal: 49000.0
    magnet_count: 3
    magnet_radius: 0.150
    magnet_force: 116.0
    modal_damping: [0.029, 0.014, 0.032]
    track_radius: 0.188
    track_angle_deg: 3.0
    friction_coefficient: 0.4
    static_friction_coefficient: 0.5
    restitution: 0.2
    part_pitch: 0.025
    frame_id: line1_feeder_b
    publish_rate: 0.0

# BFV with a heavier load of parts (8 kg) and a weaker drive (300 N per magnet)
/line1/feeder_c/feeder_model_node:
  ros__parameters:
    architecture: vertical
    base_mass: 39.0
    bowl_mass: 24.0
    parts_mass: 8.0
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
    magnet_force: 300.0
    modal_damping: [0.046, 0.048, 0.013]
    track_radius: 0.1605
    track_angle_deg: 3.0
    friction_coefficient: 0.4
    static_friction_coefficient: 0.5
    restitution: 0.2
    part_pitch: 0.025
    frame_id: line1_feeder_c
    publish_rate: 0.0

# BFT with stiffer springs (600 N/mm) and a light load (2 kg)
/line2/feeder_a/feeder_model_node:
  ros__parameters:
    architecture: tangential
    base_mass: 104.0
    bowl_mass: 28.0
    parts_mass: 2.0
    base_inertia: 2.15
    bowl_inertia: 0.70
    spring_stiffness: 600000.0
    spring_count: 3
    spring_radius: 0.188
    spring_angle_deg: 75.0
    spring_twist_deg: 4.0
    mount_count: 3
    mount_radius: 0.165
    mount_stiffness_vertical: 180000.0
    mount_stiffness_horizontal: 49000.0
    magnet_count: 3
    magnet_radius: 0.150
    magnet_force: 116.0
    modal_damping: [0.029, 0.014, 0.032]
    track_radius: 0.188
    track_angle_deg: 3.0
    friction_coefficient: 0.4
    static_friction_coefficient: 0.5
    restitution: 0.2
    part_pitch: 0.025
    frame_id: line2_feeder_a
    publish_rate: 0.0
