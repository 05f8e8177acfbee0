% expect: consistency
#const granularity = 0.
joint(1..3). angle(0).
