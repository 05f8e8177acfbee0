% Forward manipulation: the paper's Figure 5 base encoding, corrected.
% A link J turns holding J-1 (link 1 holds the fixed reference, joint 0) and
% every link above J turns with it. One action per step, one granularity step
% per action, with wrap-around (r8/r9).
%
% Program parts (clingo multi-shot, the incmode layout):
%   base      - r1..r4, the KB facts are added to it;
%   step(t)   - the action at step t, leading from state t-1 to state t;
%   check(t)  - r15, the goal at step t, switched on by the external query(t).
% The iterative-deepening driver grounds step(1..T) and check(T) and sets
% query(T) true; so `timemax` of the paper is T here.
%
% Corrections of the printed Figure 5 (see docs/encodings.md):
%  [E1] r14 tests `not changeAngle(J1,_,_,T)`, arity 4, while changeAngle has
%       arity 5: the test was always true, so a moved link kept its old angle
%       as well as the new one. Here the arity is 5.
%  [E2] r5 allowed actions only for 0 < T < timemax, so step 0 -> 1 was idle and
%       a plan of L actions needed timemax = L+1. Here the action of step t
%       leads from t-1 to t, t = 1..T: a plan of L actions has horizon L.
%  [E3] Every link has exactly one angle at every step (constraint u1): this
%       is what [E1] broke; it is kept as a guard for edited encodings.
%  [E4] r11 is restricted to real links (J1 > 0 is implied by J1 > J2 >= 0).

#program base.
joint(0).                                   % r1
hasAngle(0,0,0).                            % r2
isLinked(0,1).                              % r3
isLinked(J1,J2) :- isLinked(J2,J1).         % r4
link(J) :- joint(J), J > 0.

#program step(t).
% r5: at most one action per step; J1 turns, J2 = J1-1 is held.
{ changeAngle(J1,J2,A,Ai,t) : joint(J1), joint(J2), J1 > J2, isLinked(J1,J2),
                              angle(A), hasAngle(J1,Ai,t-1), A != Ai } 1.
% r6-r9: the new angle is one granularity step away, with wrap-around.
ok(J1,J2,A,Ai,t) :- changeAngle(J1,J2,A,Ai,t), (A+granularity)\360 = Ai\360, A < Ai.   % r6
ok(J1,J2,A,Ai,t) :- changeAngle(J1,J2,A,Ai,t), (Ai+granularity)\360 = A\360, A > Ai.   % r7
ok(J1,J2,A,0,t)  :- changeAngle(J1,J2,A,0,t), A = 360-granularity.                    % r8
ok(J1,J2,0,A,t)  :- changeAngle(J1,J2,0,A,t), A = 360-granularity.                    % r9
:- changeAngle(J1,J2,A,Ai,t), not ok(J1,J2,A,Ai,t).                                    % r10
% r11: the links above the turned one turn by the same amount. [E4]
affected(J1,An,Ac,t) :- changeAngle(J2,_,A,Ap,t), hasAngle(J1,Ac,t-1), link(J1), J1 > J2,
                        angle(An), An = |(Ac + (A-Ap)) + 360| \ 360.
hasAngle(J1,A,t) :- changeAngle(J1,_,A,_,t).                                           % r12
hasAngle(J1,A,t) :- affected(J1,A,_,t).                                                % r13
hasAngle(J1,A,t) :- hasAngle(J1,A,t-1), not changeAngle(J1,_,_,_,t),                   % r14 [E1]
                    not affected(J1,_,_,t).
:- link(J), not 1 { hasAngle(J,A,t) : angle(A) } 1.                                    % u1 [E3]

#program check(t).
#external query(t).
:- query(t), goal(J,A), not hasAngle(J,A,t).                                           % r15

#show changeAngle/5.
