% A 5-link instance whose angle-only shortest plan (6 forward actions) makes the
% object overlap itself on the 5-link preset in the Baxter cell; the geometric
% planner needs a longer plan (solver/core/tests/issue_4_angle_optimum_self_collides.rs).
joint(1..5). isLinked(1,2). isLinked(2,3). isLinked(3,4). isLinked(4,5).
angle(0). angle(90). angle(180). angle(270). #const granularity = 90. time(0..timemax).
hasAngle(1,0,0). hasAngle(2,90,0). hasAngle(3,180,0). hasAngle(4,90,0). hasAngle(5,180,0).
goal(1,90). goal(2,0). goal(3,90). goal(4,180). goal(5,180).
