# The generated C compiled alone with the hand-written hybrid integrator: no Python at run time.
#   make run    build vangogh_demo, write s2.txt (needs the package, for the preset's numbers), run it
# GEN and RT point at generated/c and vangogh_codegen/runtime/c (defaults: this repository's).
CC ?= cc
PYTHON ?= python3
PRESET ?= s2
GEN ?= ../../generated/c
RT ?= ../../vangogh_codegen/runtime/c
CFLAGS ?= -std=c99 -O2 -ffp-contract=off -Wall -Wextra -pedantic

SOURCES := main.c $(GEN)/vangogh_com2.c $(GEN)/vangogh_com2_painting.c $(RT)/vg_hybrid.c

.PHONY: all run clean

all: vangogh_demo

vangogh_demo: $(SOURCES)
	$(CC) $(CFLAGS) -I$(GEN) -I$(RT) $(SOURCES) -o $@ -lm

$(PRESET).txt: write_inputs.py
	$(PYTHON) write_inputs.py $(PRESET) > $@

run: vangogh_demo $(PRESET).txt
	./vangogh_demo $(PRESET).txt

clean:
	rm -f vangogh_demo *.txt
