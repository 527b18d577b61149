/* The initial situation of Reiter (KR'98), Section 6.1, as printed. */
:- multifile robotLocation/2, start/2.

robotLocation(cm, s0). start(s0, 0).
wantsCoffee(sue, 140, 160).
wantsCoffee(bill, 100, 110).
wantsCoffee(joe, 90, 100).
wantsCoffee(mary, 130, 170).
travelTime0(cm, office(sue), 15).
travelTime0(cm, office(mary), 10).
travelTime0(cm, office(bill), 8).
travelTime0(cm, office(joe), 10).
