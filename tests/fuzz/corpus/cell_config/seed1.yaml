fps: 30
perception_window: 1.0
speeds: [0.014, 0.019]
seed: 3
fast_table: false
fast_start_position: [0.4, -0.4, 0.35]
