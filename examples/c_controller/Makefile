# The C controller library with the compiled plant: no Python at run time.
#   make run    build vgc_demo, write s6.txt (needs the package, for the preset's numbers), run it
# CTL, GEN and RT point at generated/controller/com2, generated/c and vangogh_codegen/runtime/c.
CC ?= cc
PYTHON ?= python3
PRESET ?= s6-quality-control
CTL ?= ../../generated/controller/com2
GEN ?= ../../generated/c
RT ?= ../../vangogh_codegen/runtime/c
CFLAGS ?= -std=c99 -O2 -ffp-contract=off -Wall -Wextra -Werror -pedantic

SOURCES := main.c $(CTL)/vgc.c $(RT)/sil/vgc_sil.c $(GEN)/vangogh_com2_painting.c $(RT)/vg_hybrid.c

.PHONY: all run clean

all: vgc_demo

vgc_demo: $(SOURCES)
	$(CC) $(CFLAGS) -I$(CTL) -I$(GEN) -I$(RT) $(SOURCES) -o $@ -lm

s6.txt: write_inputs.py
	$(PYTHON) write_inputs.py $(PRESET) > $@

run: vgc_demo s6.txt
	./vgc_demo s6.txt

clean:
	rm -f vgc_demo *.txt
