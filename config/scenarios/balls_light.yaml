# Paper, ball task, "light": one push on the end-effector per ball, while the hand is over the
# open drawer going for that ball (DESIGN.md §4).
task: balls
events:
  - when: {balls_removed: 0, ee_over_drawer: true}
    delay: 1.0
    do: {push_ee: {force: [0.0, 25.0, 0.0], duration: 0.5}}
  - when: {balls_removed: 1, ee_over_drawer: true}
    delay: 1.0
    do: {push_ee: {force: [0.0, -25.0, 0.0], duration: 0.5}}
  - when: {balls_removed: 2, ee_over_drawer: true}
    delay: 1.0
    do: {push_ee: {force: [0.0, 25.0, 0.0], duration: 0.5}}
