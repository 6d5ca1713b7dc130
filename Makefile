# The two entry points of the README. Each installs what is missing (the Rust check,
# Mesa's software Vulkan driver for the headless renderer, netcat for the protocol tests,
# a Python virtual environment in target/venv with the reference consumers that tests
# check against: pycocotools, scikit-image with SciPy, junitparser, and OpenCV for the
# example recognizer plug-in),
# builds and runs.

CARGO ?= cargo
OUT ?= target/run

.PHONY: run test bench deps model

deps:
	@scripts/ensure-rust.sh
	@sh scripts/install-vulkan.sh
	@sh scripts/install-test-tools.sh
	@sh scripts/install-python-tools.sh

# The main job: the chapter's 18 assembly cycles (7.2) in the simulated cell; prints Table 1
# and the summary, and writes table1.csv, table1.json, figures 20-22 and report.html.
run: deps
	$(CARGO) build --release --quiet
	target/release/twin run --cycles 18 --seed 1 --jobs 2 --out $(OUT)

# The cell's built-in Fuzzy ARTMAP network (models/cell-artmap.json), remade from scratch:
# 2808 CFD&POSE patterns of rendered frames of the cell (pegs of 20-30 mm on the belt), then
# training at vigilance 0. A test checks that this gives the committed file byte for byte.
model: deps
	$(CARGO) build --release --quiet
	rm -rf target/model
	target/release/twin dataset --source render --patterns 2808 --seed 1 --format csv --out target/model
	target/release/twin train target/model/patterns.csv --out models/cell-artmap.json --vigilance 0 --seed 1

# The whole test suite: the crate's, then the Python package's (python/tests, pytest in
# target/pyvenv against the CLI binary `cargo test` built).
# The tests run a thread a core, each with its own renderer: lavapipe rasterises on the
# test's own thread (LP_NUM_THREADS=0) rather than starting a thread a core for every
# renderer (the integration tests took 143 s instead of 160 on two cores). Set
# LP_NUM_THREADS to choose otherwise.
test: deps
	LP_NUM_THREADS=$${LP_NUM_THREADS:-0} $(CARGO) test
	@sh scripts/install-python-package.sh
	target/pyvenv/bin/python -m pytest -q python/tests

# The criterion benchmarks (release build).
bench: deps
	$(CARGO) bench
