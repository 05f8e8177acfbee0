% The 3 × 40 cm object (config/objects/3x40.toml) from [90, 180, 270] to
% [180, 270, 270]: two actions, the second turning link 3 from 0° to 270°.
% With config/scenarios/flick-mid-rotation.toml a person turns link 3 back by
% 90° just after that rotation starts; finishing it would push link 3 off the
% table, so the supervisor's motion monitor must stop the arm (test
% tests/tests/faults.rs `a_person_moving_the_turned_link_mid_rotation_stops_the_arm`;
% found by `artic soak --seed 2026`, episode 12).
angle(0).
angle(90).
angle(180).
angle(270).
#const granularity = 90.
time(0..timemax).
joint(1..3).
hasAngle(1,90,0).
hasAngle(2,180,0).
hasAngle(3,270,0).
isLinked(1,2).
isLinked(2,3).
goal(1,180).
goal(2,270).
goal(3,270).
