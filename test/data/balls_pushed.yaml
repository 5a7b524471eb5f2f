# Test-bag scenario for the ball task (tools/record_test_bags.sh): the shipped balls_light and
# balls_strong pushes wait for the hand to be over the drawer, which the ball episode does not
# reach within the 20 s a test bag can afford; these fire by time instead, sideways on the hand
# like balls_light's.
task: balls
events:
  - when: {time: 6.0}
    do: {push_ee: {force: [0.0, 25.0, 0.0], duration: 0.5}}
  - when: {time: 12.0}
    do: {push_ee: {force: [0.0, -25.0, 0.0], duration: 0.5}}
