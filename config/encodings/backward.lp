% Backward manipulation (paper §6): a link J < n turns holding J+1, and every
% link below J turns with it (so the object's base point moves). The last link
% can never turn. Same parts and corrections as forward.lp ([E1]-[E4]).

#program base.
joint(0).                                   % r1 (kept so that KBs and encodings match forward.lp)
hasAngle(0,0,0).                            % r2
isLinked(J1,J2) :- isLinked(J2,J1).         % r4
link(J) :- joint(J), J > 0.

#program step(t).
% r5 (backward): J1 turns, J2 = J1+1 is held; joint 0 never turns.
{ changeAngle(J1,J2,A,Ai,t) : link(J1), link(J2), J1 < J2, isLinked(J1,J2),
                              angle(A), hasAngle(J1,Ai,t-1), A != Ai } 1.
ok(J1,J2,A,Ai,t) :- changeAngle(J1,J2,A,Ai,t), (A+granularity)\360 = Ai\360, A < Ai.   % r6
ok(J1,J2,A,Ai,t) :- changeAngle(J1,J2,A,Ai,t), (Ai+granularity)\360 = A\360, A > Ai.   % r7
ok(J1,J2,A,0,t)  :- changeAngle(J1,J2,A,0,t), A = 360-granularity.                    % r8
ok(J1,J2,0,A,t)  :- changeAngle(J1,J2,0,A,t), A = 360-granularity.                    % r9
:- changeAngle(J1,J2,A,Ai,t), not ok(J1,J2,A,Ai,t).                                    % r10
% r11 (backward): the links below the turned one turn by the same amount.
affected(J1,An,Ac,t) :- changeAngle(J2,_,A,Ap,t), hasAngle(J1,Ac,t-1), link(J1), J1 < J2,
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
