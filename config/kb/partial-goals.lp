% Goals on links 2 and 5 only (a partial goal): the other links may end anywhere.
joint(1..5). isLinked(1,2). isLinked(2,3). isLinked(3,4). isLinked(4,5).
angle(0). angle(45). angle(90). angle(135). angle(180). angle(225). angle(270). angle(315). 
#const granularity = 45. time(0..timemax).
hasAngle(1,0,0). hasAngle(2,90,0). hasAngle(3,180,0). hasAngle(4,270,0). hasAngle(5,315,0).
goal(2,225). goal(5,0).
