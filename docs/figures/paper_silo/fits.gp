# written by make.sh from the .fit.csv.json files (g/s, g)
have_forced = 1
forced_Q_ini = 3.840719122375068
forced_Q_ini_lo = 2.129950296518787
forced_Q_ini_hi = 5.551487948231348
forced_Q_end = 12.199870007247515
forced_Q_end_lo = 11.322591742493548
forced_Q_end_hi = 13.07714827200148
forced_M_decay = 25.731675247483807
forced_M_decay_lo = 13.723611293219303
forced_M_decay_hi = 37.73973920174831
forced_theory_Q_end = 37.25236600370497
forced_theory_Q_ini = 2.260317529253609
forced_empirical_Q_end = 7.570616091372409
forced_beverloo = 3.4388665212646785
have_free = 0
