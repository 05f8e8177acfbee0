% expect: found `∀`
jöint(1). ∀
