# The two entry points of the README. Each installs what is missing (the Rust check,
# Mesa's software Vulkan driver for the headless renderer, pycocotools for the test of the
# COCO files), builds and runs.

CARGO ?= cargo
OUT ?= target/run

.PHONY: run test bench deps

deps:
	@scripts/ensure-rust.sh
	@sh scripts/install-vulkan.sh
	@sh scripts/install-pycocotools.sh

# The main job: render both zones of the default cell and recognise them (perspective
# corrected with the scene's camera), then recognise the drawn example frames in assets/.
run: deps
	$(CARGO) build --release --quiet
	@mkdir -p $(OUT)
	target/release/twin render --zone 1 --seed 1 --out $(OUT)/zone1.png
	target/release/twin recognize --scene scenes/cell.toml --zone 1 $(OUT)/zone1.png
	target/release/twin render --zone 2 --seed 1 --out $(OUT)/zone2.png
	target/release/twin recognize --scene scenes/cell.toml --zone 2 $(OUT)/zone2.png
	target/release/twin recognize assets/zone1_nominal.png assets/zone1_dim_turned.png assets/zone1_bright_cut.png
	target/release/twin recognize --zone 2 assets/zone2_blocks.png

# The whole test suite.
test: deps
	$(CARGO) test

# The criterion benchmarks (release build).
bench: deps
	$(CARGO) bench
