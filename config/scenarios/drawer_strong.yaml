# Paper, drawer task, "strong": the light push, then hold the drawer shut the first time the
# robot pulls the handle (DESIGN.md §4).
task: drawer
events:
  - when: {ee_within: 0.25}
    do: {push_ee: {force: [0.0, 30.0, 10.0], duration: 0.6}}
  - when: {first_pull: true}
    do: {hold_drawer: {duration: 3.0, max_force: 100.0}}
