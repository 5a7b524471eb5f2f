# Paper, ball task, "strong": two pushes on the end-effector per ball: one over the drawer
# going for it, one right after it is grasped (DESIGN.md §4).
task: balls
events:
  - when: {balls_removed: 0, ee_over_drawer: true}
    delay: 1.0
    do: {push_ee: {force: [0.0, 25.0, 0.0], duration: 0.5}}
  - when: {ball_grasped: 1}
    delay: 0.3
    do: {push_ee: {force: [0.0, -25.0, 0.0], duration: 0.5}}
  - when: {balls_removed: 1, ee_over_drawer: true}
    delay: 1.0
    do: {push_ee: {force: [0.0, -25.0, 0.0], duration: 0.5}}
  - when: {ball_grasped: 2}
    delay: 0.3
    do: {push_ee: {force: [0.0, 25.0, 0.0], duration: 0.5}}
  - when: {balls_removed: 2, ee_over_drawer: true}
    delay: 1.0
    do: {push_ee: {force: [0.0, 25.0, 0.0], duration: 0.5}}
  - when: {ball_grasped: 3}
    delay: 0.3
    do: {push_ee: {force: [0.0, -25.0, 0.0], duration: 0.5}}
