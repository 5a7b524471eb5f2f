# Training view sets for the synthetic drawer scene (vision/synthetic.py; the wall is the plane
# z = 0, cameras at z > 0, image up = +y). Used by the demo commands in doc/vision.md and by the
# tests. Labels are the drawer task's vision classes (config/tasks/drawer_opening.yaml).
view_sets:
  - {label: drawer_far, kind: distance, count: 60, target: [0.0, 0.1, 0.0],
     direction: [0.0, 0.0, 1.0], distance: [0.85, 1.1], azimuth_deg: [-25, 25],
     elevation_deg: [-15, 20], target_jitter_m: 0.1, angle_deg: 4, up: [0.0, 1.0, 0.0]}
  - {label: pregrasp_view, kind: sphere, count: 60, eye: [0.0, 0.165, 0.25],
     target: [0.0, 0.165, 0.0], radius_m: 0.03, angle_deg: 4, up: [0.0, 1.0, 0.0]}
  - {label: front_plate_view, kind: disk, count: 60, eye: [0.0, 0.23, 0.09],
     target: [0.0, 0.23, 0.0], radius_m: 0.04, angle_deg: 3, up: [0.0, 1.0, 0.0]}
