% expect: consistency

