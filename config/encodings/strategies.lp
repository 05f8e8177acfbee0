% Planning strategies other than iterative deepening (paper §6). Each part is
% grounded once, together with base and step(1..h) of a mode encoding, for a
% fixed horizon h; the goal externals query(t) all stay false.

% optsat: the solver's heuristic prefers to leave every action out (sign
% false first), so models with few actions come first, and clingo's
% optimisation then proves the least number of actions. The plan is shortest
% when the optimum is proven within the time limit; otherwise the best plan
% found is returned and marked not optimal. Needs --heuristic=Domain (set by
% artic).
#program optsat(h).
:- goal(J,A), not hasAngle(J,A,h).
#heuristic changeAngle(J1,J2,A,Ai,T) : changeAngle(J1,J2,A,Ai,T). [1,false]
#minimize { 1,T : changeAngle(_,_,_,_,T) }.

% choice: a choice rule selects the time step at which the goals hold, and the
% solver returns the first plan it finds: no guarantee of a shortest plan.
#program choice(h).
1 { last(T) : T = 0..h } 1.
:- last(T), goal(J,A), not hasAngle(J,A,T).
:- last(T), changeAngle(_,_,_,_,T2), T2 > T.
