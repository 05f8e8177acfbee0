% Consistency checking of a knowledge base (paper §4.2), rules c1a..c14.
% Instead of failing, each rule derives violation(Rule, Atom) naming the
% offending atom, so that a checker can report every violation with its rule
% id (the native checker in solver/core/src/consistency.rs reports the same pairs).
% Rules the paper's encoding leaves out (k1..k6) are checked natively only.

violation(c1a, isLinked(J1,J2)) :- isLinked(J1,J2), not joint(J1).
violation(c1b, isLinked(J1,J2)) :- isLinked(J1,J2), not joint(J2).
violation(c2,  isLinked(J,J))   :- isLinked(J,J).
violation(c3a, hasAngle(J,A,T)) :- hasAngle(J,A,T), not joint(J).
violation(c3b, hasAngle(J,A,T)) :- hasAngle(J,A,T), not angle(A).
violation(c3c, hasAngle(J,A,T)) :- hasAngle(J,A,T), not time(T).
violation(c4a, goal(J,A))       :- goal(J,A), not joint(J).
violation(c4b, goal(J,A))       :- goal(J,A), not angle(A).
moreThanOneGoal(J) :- joint(J), #count{ A : goal(J,A) } > 1.                           % c5
violation(c6, goal(J,A))        :- joint(J), moreThanOneGoal(J), goal(J,A).            % c6
oneStartingAngle(J) :- joint(J), #count{ A : hasAngle(J,A,0) } = 1.                    % c7
violation(c8, joint(J))         :- joint(J), not oneStartingAngle(J), not hasAngle(J,_,0).   % c8
violation(c8, hasAngle(J,A,0))  :- joint(J), not oneStartingAngle(J), hasAngle(J,A,0).       % c8
violation(c9, time(0))          :- not time(0).
violation(c10, angle(0))        :- not angle(0).
possibleAngle(0).                                                                      % c11
possibleAngle(X) :- possibleAngle(Y), X = Y + granularity, X < 360, granularity > 0.  % c12 [E5]
violation(c13, angle(X))        :- possibleAngle(X), not angle(X).
violation(c14, angle(X))        :- angle(X), not possibleAngle(X).

#show violation/2.
% [E5] c12 as printed loops for ever when granularity <= 0 (X = Y + G < 360 has
% no end); the guard keeps possibleAngle = {0}, as the paper's rule gives for
% granularity 0 (k4 reports the granularity itself).
