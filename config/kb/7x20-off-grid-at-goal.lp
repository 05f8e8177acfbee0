% Issue 30's soak (seed 30, episode 2): the 7 x 20 cm object at its goal after a
% person turned link 6 by +49.3 degrees (joint 6 off the grid). No executable plan
% exists in both mode from base point 0.7,0.3; the full search runs out of budget
% and the relaxation proves it (docs/geometry.md, "When the budget runs out").
joint(1..7). angle(0). angle(90). angle(180). angle(270).
isLinked(1,2). isLinked(2,3). isLinked(3,4). isLinked(4,5). isLinked(5,6). isLinked(6,7).
hasAngle(1,270,0). hasAngle(2,180,0). hasAngle(3,180,0). hasAngle(4,90,0). hasAngle(5,0,0). hasAngle(6,139.3,0). hasAngle(7,229.3,0).
time(0..timemax).
goal(1,270). goal(2,180). goal(3,180). goal(4,90). goal(5,0). goal(6,90). goal(7,180).
#const granularity = 90.
