# Paper, drawer task, "light": push the end-effector during the approach (DESIGN.md §4).
task: drawer
events:
  - when: {ee_within: 0.25}       # tool within 25 cm in front of the drawer plate
    do: {push_ee: {force: [0.0, 30.0, 10.0], duration: 0.6}}
