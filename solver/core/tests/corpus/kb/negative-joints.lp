% expect: consistency
joint(-5..-1).
