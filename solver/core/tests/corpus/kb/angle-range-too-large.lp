% expect: larger than 1000000 values
angle(0..3600000000000).
