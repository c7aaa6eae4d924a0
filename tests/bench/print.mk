# Prints a make variable of the pipelines (tests/bench/preset_cost.py):
#   make -f pipelines/paper.mk -f tests/bench/print.mk SIZE=paper print-ST
print-%:
	@echo '$($*)'
