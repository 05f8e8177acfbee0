% expect: unclosed `(` in `joint`
joint(1..5
