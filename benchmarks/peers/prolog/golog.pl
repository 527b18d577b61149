/* The temporal GOLOG interpreter of Reiter, "Sequential, Temporal GOLOG" (KR'98): the
   interpreter of Section 3 with the temporal primitive-action clause and start/2 of Section 6,
   ported from the paper's printed text (written for ECLiPSe 3.5) to SWI-Prolog 9 with clpr.

   Used by benchmarks/peers/interpreters.py as the peer of `tgolc interpret`. The repairs the
   printed code needs to run under SWI-Prolog are marked with their ids (D1-D7), as listed in
   benchmarks/README.md, section "Peers":
     D1 libraries are loaded before the operator declarations (SWI's user operators are
        inherited by every module loaded later; `:` at 950 breaks library source);
     D2 multifile / discontiguous / dynamic declarations, singleton warnings off;
     D3 ECLiPSe's real constraints $=, $<>, $>=, $>, $<=, $< (and the printed <=) as clpr
        constraints; rmin(T) as clpr's minimize(T), which fixes T at its infimum;
     D4 no blank between a functor and its "(";
     D5 the if clause parenthesised: with both : and # at op(950, xfy), the printed body parses
        as ?(P) : (E1 # (?(-P) : E2)), so the else branch could never run;
     D6 the third sub/4 clause guarded by \+ var(T1) (unifying a clpr variable with an atom
        raises a type error in SWI's clpr);
     D7 `not G` written `\+ G`.
*/

% D1: every library this program or clpr needs, loaded before the operators below.
:- use_module(library(clpr)).
:- use_module(library(lists)).
:- use_module(library(apply)).
:- use_module(library(ugraphs)).
:- use_module(library(statistics)).
:- use_module(library(prolog_stack)).
:- use_module(library(ansi_term)).
:- use_module(library(error)).
:- use_module(library(debug)).
:- use_module(library(readutil)).
:- use_module(library(option)).
:- use_module(library(predicate_options)).
:- use_module(library(time)).

% D2
:- multifile restoreSitArg/3, start/2.
:- discontiguous restoreSitArg/3, start/2.
:- dynamic proc/2.
:- style_check(-singleton).

% D3: the operators of ECLiPSe's constraints over the reals (defined at the end of this file).
:- op(700, xfx, [$=, $<>, $>=, $>, $<=, $<, <=]).

/* ---- paper code (Section 3), with the Section 6 changes ---- */

:- op(950, xfy, [:]).   /* Sequence. */
:- op(950, xfy, [#]).   /* Nondeterministic action choice. */
:- op(800, xfy, [&]).   /* Conjunction */
:- op(850, xfy, [v]).   /* Disjunction */
:- op(870, xfy, [=>]).  /* Implication */
:- op(880, xfy, [<=>]). /* Equivalence */

do(E1 : E2, S, S1) :- do(E1, S, S2), do(E2, S2, S1).
do(?(P), S, S) :- holds(P, S).                                          % D4
do(E1 # E2, S, S1) :- do(E1, S, S1) ; do(E2, S, S1).
do(if(P, E1, E2), S, S1) :-                                             % D4
    do((?(P) : E1) # (?(-P) : E2), S, S1).                              % D5
do(star(E), S, S1) :- S1 = S ; do(E : star(E), S, S1).
do(while(P, E), S, S1) :-
    do(star(?(P) : E) : ?(-P), S, S1).                                  % D4
do(pi(V, E), S, S1) :- sub(V, _, E, E1), do(E1, S, S1).
do(E, S, S1) :- proc(E, E1), do(E1, S, S1).
/* Section 6: the temporal primitive-action clause replaces the untimed one. */
do(E, S, do(E, S)) :- primitive_action(E),
                      poss(E, S), start(S, T1),
                      time(E, T2), T1 <= T2.

/* Section 6: start is a new predicate taking a situation argument. */
start(do(A, S), T) :- time(A, T).

/* sub(Name, New, T1, T2): T2 is T1 with Name replaced by New. */

sub(X1, X2, T1, T2) :- var(T1), T2 = T1.
sub(X1, X2, T1, T2) :- \+ var(T1), T1 = X1, T2 = X2.                     % D7
sub(X1, X2, T1, T2) :- \+ var(T1), \+ T1 = X1, T1 =.. [F|L1],            % D6, D7
    sub_list(X1, X2, L1, L2), T2 =.. [F|L2].
sub_list(X1, X2, [], []).
sub_list(X1, X2, [T1|L1], [T2|L2]) :-
    sub(X1, X2, T1, T2), sub_list(X1, X2, L1, L2).

/* The holds predicate implements the Lloyd-Topor transformations on test conditions. */

holds(P & Q, S) :- holds(P, S), holds(Q, S).
holds(P v Q, S) :- holds(P, S); holds(Q, S).
holds(P => Q, S) :- holds(-P v Q, S).
holds(P <=> Q, S) :- holds((P => Q) & (Q => P), S).
holds(-(-P), S) :- holds(P, S).
holds(-(P & Q), S) :- holds(-P v -Q, S).
holds(-(P v Q), S) :- holds(-P & -Q, S).
holds(-(P => Q), S) :- holds(-(-P v Q), S).
holds(-(P <=> Q), S) :-
    holds(-((P => Q) & (Q => P)), S).
holds(-all(V, P), S) :- holds(some(V, -P), S).
/* Negation by failure */
holds(-some(V, P), S) :- \+ holds(some(V, P), S).                       % D7
holds(-P, S) :- isAtom(P), \+ holds(P, S).                              % D7
holds(all(V, P), S) :- holds(-some(V, -P), S).
holds(some(V, P), S) :- sub(V, _, P, P1), holds(P1, S).

/* The following clause treats the holds predicate for all atoms, including Prolog system
   predicates. For this to work properly, the GOLOG programmer must provide, for all atoms
   taking a situation argument, a clause giving the result of restoring its suppressed
   situation argument, for example:
       restoreSitArg(ontable(X),S,ontable(X,S)). */

holds(A, S) :- restoreSitArg(A, S, F), F ;
               \+ restoreSitArg(A, S, F), isAtom(A), A.                 % D7

isAtom(A) :- \+ (A = -W ; A = (W1 & W2) ;                               % D7
                 A = (W1 => W2) ; A = (W1 <=> W2) ;
                 A = (W1 v W2) ; A = some(X, W) ; A = all(X, W)).

restoreSitArg(poss(A), S, poss(A, S)).

/* ---- end of paper code ---- */

% D3: ECLiPSe's constraints over the reals, as clpr constraints.
X $= Y :- {X =:= Y}.
X $<> Y :- {X =\= Y}.
X $>= Y :- {X >= Y}.
X $> Y :- {X > Y}.
X $<= Y :- {X =< Y}.
X $< Y :- {X < Y}.
X <= Y :- {X =< Y}.
rmin(T) :- minimize(T).
