% expect: out of range
joint(99999999999999999999999).
