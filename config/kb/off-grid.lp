% The paper's Figure 4 after a person's hand: link 3 turned about joint 2 by
% +37.5°, so links 3..5 lie 37.5° off the grid (an off-grid start, written with
% decimals; docs/geometry.md, "Off-grid starts"). One action, a partial move,
% brings joint 2 back onto the grid; the rest is the paper's plan.
joint(1..5). angle(0). angle(90). angle(180). angle(270).
isLinked(1,2). isLinked(2,3). isLinked(3,4). isLinked(4,5).
hasAngle(1,90,0). hasAngle(2,180,0). hasAngle(3,217.5,0).
hasAngle(4,307.5,0). hasAngle(5,307.5,0). time(0..timemax).
goal(1,270). goal(2,270). goal(3,180). goal(4,270).
goal(5,270). #const granularity = 90.
