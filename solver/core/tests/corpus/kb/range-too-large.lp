% expect: range 1..4000000000 is larger than 1000000 values
joint(1..4000000000).
