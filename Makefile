# The two entry points of the README. Each installs what is missing, builds and runs.

CARGO ?= cargo

.PHONY: run test bench deps

deps:
	@scripts/ensure-rust.sh

# The main job: recognise the example frames in assets/.
run: deps
	$(CARGO) run --release --quiet -- recognize assets/zone1_nominal.png assets/zone1_dim_turned.png assets/zone1_bright_cut.png

# The whole test suite.
test: deps
	$(CARGO) test

# The criterion benchmarks (release build).
bench: deps
	$(CARGO) bench
