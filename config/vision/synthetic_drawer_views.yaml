# Training view sets for the synthetic drawer scene (vision/synthetic.py): the view-set format
# of vision/view_sets.py, the one of config/views/view_sets.yaml, with poses in the scene's
# frame: the wall is the plane z = 0, cameras at z > 0, image up = +y (so the range kind's
# azimuth turns about y). Used by the demo commands in doc/vision.md and by the tests:
#   record_views render --view-sets config/vision/synthetic_drawer_views.yaml \
#       --task drawer_opening --bag synthetic_drawer.bag
# The classes are the drawer task's vision classes (config/tasks/drawer_opening.yaml).
tasks:
  drawer_opening:
    views_per_world: 4   # the synthetic renderer has one scene: nothing to randomise
    goal_views:
      pregrasp: pregrasp_view
    classes:
      # free space: the drawer from about 1 m, various directions
      drawer_far:
        kind: range
        eye: [0.0, 0.1, 1.0]
        target: [0.0, 0.1, 0.0]
        up: [0.0, 1.0, 0.0]
        axis: [0.0, 1.0, 0.0]
        distance: [0.85, 1.1]
        azimuth_deg: 25
        elevation_deg: [-15, 20]
        target_jitter: 0.1
        angle_deg: 4
        count: 60
        seed: 1
        held_out_count: 20
        held_out_seed: 101
      # pre-grasp: a small sphere around the view 0.25 m in front of the handle
      pregrasp_view:
        kind: sphere
        eye: [0.0, 0.165, 0.25]
        target: [0.0, 0.165, 0.0]
        up: [0.0, 1.0, 0.0]
        radius: 0.03
        angle_deg: 4
        count: 60
        seed: 2
        held_out_count: 20
        held_out_seed: 102
      # front-plate contact: 9 cm from the plate above the handle, anywhere on a disk parallel
      # to it
      front_plate_view:
        kind: disk
        eye: [0.0, 0.23, 0.09]
        target: [0.0, 0.23, 0.0]
        up: [0.0, 1.0, 0.0]
        disk_axes: [x, y]
        radius: 0.04
        angle_deg: 3
        count: 60
        seed: 3
        held_out_count: 20
        held_out_seed: 103
