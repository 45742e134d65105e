"""Studies: sets of runs with their own data, plan and write-up, on top of the library (they use
``runs``, ``results``, ``report``; nothing below imports them). ``thesis``: chapter 5 of the thesis,
reproduced (``vangogh reproduce``)."""
