% expect: ground facts only
joint(X) :- angle(X).
