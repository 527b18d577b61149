/* The coffee delivery robot of Reiter (KR'98), Section 6.1, as printed, without its initial
   situation: the instance (robotLocation(cm,s0), start(s0,T), wantsCoffee/3, travelTime0/3) is
   consulted from a separate facts file (paper_coffee.pl for the paper's instance, or one written
   by benchmarks/peers/coffee_facts.py from a .gol instance).

   Repairs (benchmarks/README.md, "Peers"): D4 and D7 as in golog.pl; the one "less or equal"
   glyph of the extracted text written $<=;
     C1 deliverCoffee: three misplaced parentheses put back where the pseudo-code printed just
        before it has them (t inside some(t, ...), the implication inside all(t2, ...), the if
        inside pi(rloc, ...));
     C2, C3 deliverOneCoffee and goto closed (one and two ")" were missing);
     C4 loader housekeeping (the directives below). */

:- ensure_loaded(golog).                                                % C4
:- style_check(-singleton).                                            % C4
:- multifile robotLocation/2, start/2.                                 % C4: the facts file adds
:- discontiguous restoreSitArg/3, robotLocation/2.                     % C4

/* ---- paper code (Section 6.1) ---- */

/* GOLOG Procedures */

proc(deliverCoffee(T),                                                  % C1
     ?(some(t, now(t) & t $<= T)) :
     (?(all(p, all(t1, all(t2, wantsCoffee(p, t1, t2) => hasCoffee(p)))))
      #
      pi(rloc, ?(robotLocation(rloc)) :
         if(rloc = cm,
            /* THEN */
            deliverOneCoffee(T),
            /* ELSE */
            goto(cm, T) : pi(t, ?(now(t)) : deliverOneCoffee(t)))))).

proc(deliverOneCoffee(T),
     pi(p, pi(t1, pi(t2, pi(wait, pi(travTime,
        ?(wantsCoffee(p, t1, t2) & -hasCoffee(p) &
          wait $>= 0 &
          travelTime(cm, office(p), travTime) &
          t1 $<= T + wait + travTime & T + wait +
          travTime $<= t2) :
        pi(t, ?(t $= T + wait) : pickupCoffee(t)) :
        pi(t, ?(now(t)) : goto(office(p), t)) :
        pi(t, ?(now(t)) : giveCoffee(p, t)) :
        pi(t, ?(now(t)) : deliverCoffee(t)))))))).                      % C2

proc(goto(L, T),
     pi(rloc, ?(robotLocation(rloc)) :
        pi(deltat, ?(travelTime(rloc, L, deltat)) :
           goBetween(rloc, L, deltat, T)))).                            % C3

proc(goBetween(Loc1, Loc2, Delta, T),
     startGo(Loc1, Loc2, T) :
     pi(t, ?(t $= T + Delta) : endGo(Loc1, Loc2, t))).

/* Preconditions for Primitive Actions */

poss(pickupCoffee(T), S) :- \+ holdingCoffee(S),
    robotLocation(cm, S).

poss(giveCoffee(Person, T), S) :- holdingCoffee(S),
    robotLocation(office(Person), S).

poss(startGo(Loc1, Loc2, T), S) :- \+ going(L, LL, S),
    \+ Loc1 = Loc2, robotLocation(Loc1, S).

poss(endGo(Loc1, Loc2, T), S) :- going(Loc1, Loc2, S).

/* Successor State Axioms */

hasCoffee(Person, do(A, S)) :-
    A = giveCoffee(Person, T) ; hasCoffee(Person, S).

robotLocation(Loc, do(A, S)) :- A = endGo(Loc1, Loc, T) ;
    robotLocation(Loc, S), \+ A = endGo(Loc2, Loc3, T).

going(Loc1, Loc2, do(A, S)) :- A = startGo(Loc1, Loc2, T) ;
    going(Loc1, Loc2, S), \+ A = endGo(Loc1, Loc2, T).

holdingCoffee(do(A, S)) :- A = pickupCoffee(T) ;
    holdingCoffee(S), \+ A = giveCoffee(Person, T).

/* Initial Situation: in the facts file (see the header). */

travelTime(L, L, 0).
travelTime(L1, L2, T) :- travelTime0(L1, L2, T) ;
    travelTime0(L2, L1, T).

/* Action occurrence time is its last argument. */

time(pickupCoffee(T), T).
time(endGo(Loc1, Loc2, T), T).
time(giveCoffee(Person, T), T).
time(startGo(Loc1, Loc2, T), T).

/* Restore situation arguments to fluents. */

restoreSitArg(robotLocation(Rloc), S,
    robotLocation(Rloc, S)).
restoreSitArg(hasCoffee(Person), S,
    hasCoffee(Person, S)).
restoreSitArg(going(Loc1, Loc2), S,
    going(Loc1, Loc2, S)).
restoreSitArg(holdingCoffee, S,
    holdingCoffee(S)).

/* Primitive Action Declarations */

primitive_action(pickupCoffee(T)).
primitive_action(giveCoffee(Person, T)).
primitive_action(startGo(Loc1, Loc2, T)).
primitive_action(endGo(Loc1, Loc2, T)).

/* Fix on a solution to the temporal constraints. */

chooseTimes(s0).
chooseTimes(do(A, S)) :- chooseTimes(S),
    time(A, T), rmin(T).

/* "now" is a synonym for "start". */

now(S, T) :- start(S, T).
restoreSitArg(now(T), S, now(S, T)).

/* ---- end of paper code ---- */
