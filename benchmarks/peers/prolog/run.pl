/* The harness of benchmarks/peers/interpreters.py (not paper code): consults a domain file and
   a facts file, runs the paper's query do(Main, s0, S), chooseTimes(S) once (the first answer)
   and prints it, one action per line, oldest first:

       action<TAB>Name<TAB>Arg1<TAB>...<TAB>Time
       answer<TAB>yes|none
       seconds<TAB>CPU seconds of the query (search and chooseTimes)

   Usage: swipl run.pl -- DOMAIN.pl FACTS.pl
   (without the --, swipl would consult every .pl argument itself as a script file)
   Main is golog_main/1 of the facts file if it has one, else deliverCoffee(1) (the paper's call).
   Only built-in predicates are used here: autoloading a library after golog.pl's operators
   would read that library with them (golog.pl, D1). */

:- initialization(main, main).
:- dynamic golog_main/1.

main :-
    current_prolog_flag(argv, Argv),
    append(_, [Domain, Facts], Argv),
    consult(Domain),
    consult(Facts),
    ( golog_main(Main) -> true ; Main = deliverCoffee(1) ),
    statistics(cputime, C0),
    ( do(Main, s0, S), chooseTimes(S) -> Found = yes ; Found = none ),
    statistics(cputime, C1),
    ( Found == yes -> print_situation(S) ; true ),
    format("answer\t~w~n", [Found]),
    Seconds is C1 - C0,
    format("seconds\t~6f~n", [Seconds]).

print_situation(s0).
print_situation(do(A, S)) :-
    print_situation(S),
    A =.. [Name|Args],
    append(Plain, [T], Args),
    format("action\t~w", [Name]),
    print_args(Plain),
    format("\t~w~n", [T]).

print_args([]).
print_args([X|Xs]) :- format("\t~w", [X]), print_args(Xs).
