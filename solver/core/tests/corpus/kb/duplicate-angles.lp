% expect: consistency
hasAngle(1,0,0). hasAngle(1,0,0). hasAngle(1,90,0).
