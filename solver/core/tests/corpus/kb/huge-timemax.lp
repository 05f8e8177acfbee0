% expect: consistency
#const timemax = 99999999999.
joint(1..3). time(0..timemax).
