% expect: expected a single value, found a range
joint(1..1000). isLinked(1..1000,1..1000).
