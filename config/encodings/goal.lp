% The Goal Checker (paper §4.4): rule r15 on an observed configuration.
% The observed configuration is given as hasAngle(J,A,0) facts; the program
% has an answer set exactly when every goal holds, and shows the unmet goals
% as unmet(J,A) when it is solved with the constraint switched off.
#program base.
#external enforce.
unmet(J,A) :- goal(J,A), not hasAngle(J,A,0).
:- enforce, unmet(J,A).                                                                % r15 at the observed time
#show unmet/2.
