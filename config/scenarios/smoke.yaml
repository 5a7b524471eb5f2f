# Smoke test of every time-triggered action (test/rostest/sim_scenario.test); not a paper condition.
task: any
events:
  - when: {time: 0.5}
    do: {push_ee: {force: [0.0, 40.0, 0.0], duration: 0.5}}
  - when: {time: 1.5}
    do: {ft_bias: {wrench: [3.0, 0.0, 0.0, 0.0, 0.0, 0.0]}}
  - when: {time: 2.0}
    do: {silence_topic: {topic: fts, duration: 0.2}}
  - when: {time: 2.5}
    do: {occlude_camera: {duration: 0.5}}
  - when: {time: 0.2}
    do: {hold_drawer: {duration: 1.0}}
