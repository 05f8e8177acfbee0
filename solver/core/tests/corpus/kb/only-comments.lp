% expect: consistency
% nothing but a comment
