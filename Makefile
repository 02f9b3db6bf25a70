# flexarm -- convenience targets for a Debian 12 machine.
#
#   make demo       install missing packages, build flexarm-sim only, run the paper's arm at 1 kHz
#                   (configs/sampled/smooth_1khz.yaml: implicit MPOC, PDE observer, sensor noise; + plots as PNG)
#   make test       install missing packages, build, run the unit tests (ctest label `unit`)
#                   (among them clang_syntax_check: clang++ -fsyntax-only -Werror over src/ apps/ fuzz/)
#   make test-long  build, run the long tests (ctest label `long`)
#   make test-slurm build flexarm-sim, install slurm-wlm + munge if missing, run the Slurm test
#                   (ctest label `slurm`: a one-node cluster on this machine; root; docs/sweeps.md)
#   make docs-check build flexarm-sim + the Python module, re-run the examples README and docs/ mark
#                   and compare the quoted numbers (ctest label `docs`, tools/docs_check.py; ~1 min)
#   make paper      build, reproduce every table and figure of the paper into out/paper (~25 min)
#   make test-sanitize  ASan + UBSan build in ./build-sanitize (CMake preset asan-ubsan), unit tests under it
#   make fuzz       libFuzzer targets (clang) in ./build-fuzz, each run FUZZ_SECONDS (default 60) s
#   make validate CONFIG=FILE  print the fully resolved configuration (flexarm-sim validate)
#   make deps       only install missing Debian packages
#   make build      deps + configure + build into ./build
#   make clean      remove ./build and ./out

SHELL      := /bin/bash
BUILD_DIR  ?= build
BUILD_TYPE ?= Release
JOBS       ?= 2
PYTHON     ?= /usr/bin/python3
DEMO_CONFIG ?= configs/sampled/smooth_1khz.yaml
DEMO_NAME   ?= $(basename $(notdir $(DEMO_CONFIG)))

DEB_PACKAGES := libeigen3-dev libsundials-dev libceres-dev libcli11-dev libyaml-cpp-dev \
                libgtest-dev libbenchmark-dev cmake g++ make python3-numpy python3-matplotlib \
                pybind11-dev python3-dev python3-pytest python3-scipy \
                clang

# `clang` above: for the ctest clang_syntax_check of `make test` (tools/clang_syntax_check.sh),
# which would otherwise skip. Only for `make fuzz`: the libFuzzer runtime (libclang-rt-14-dev).
FUZZ_DEB_PACKAGES := clang libclang-rt-14-dev
FUZZ_SECONDS ?= 60

export DEBIAN_FRONTEND := noninteractive

.PHONY: all deps configure build build-cli docs-check test test-long test-slurm slurm-deps demo paper clean test-sanitize fuzz fuzz-deps validate

all: build

deps:
	@missing=""; \
	for p in $(DEB_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' "$$p" 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -z "$$missing" ]; then \
	  echo "deps: all required Debian packages are installed"; \
	  exit 0; \
	fi; \
	echo "deps: missing Debian packages:$$missing"; \
	if [ "$$(id -u)" -eq 0 ]; then \
	  apt-get update && apt-get install -y --no-install-recommends $$missing; \
	elif command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then \
	  sudo env DEBIAN_FRONTEND=noninteractive apt-get update && \
	  sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends $$missing; \
	else \
	  echo "deps: not root and no password-less sudo; please run as root:"; \
	  echo "  apt-get update && apt-get install -y --no-install-recommends$$missing"; \
	  exit 1; \
	fi

configure: deps
	cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=$(BUILD_TYPE)

build: configure
	cmake --build $(BUILD_DIR) -j$(JOBS)

# only the CLI (what `make demo` runs): no tests, benchmarks or fuzz replays
build-cli: configure
	cmake --build $(BUILD_DIR) -j$(JOBS) --target flexarm-sim

test: build
	@if ctest --test-dir $(BUILD_DIR) --output-on-failure -L unit -j$(JOBS); then \
	  echo "==> make test: PASSED (all ctest tests labelled 'unit'; long tests: make test-long)"; \
	else \
	  echo "==> make test: FAILED (see the ctest output above)"; exit 1; \
	fi

test-long: build
	@if ctest --test-dir $(BUILD_DIR) --output-on-failure -L long -j$(JOBS); then \
	  echo "==> make test-long: PASSED (all ctest tests labelled 'long')"; \
	else \
	  echo "==> make test-long: FAILED (see the ctest output above)"; exit 1; \
	fi

# only what the marked examples run: flexarm-sim and the Python module (docs/python.md's tuning example)
docs-check: configure
	cmake --build $(BUILD_DIR) -j$(JOBS) --target flexarm-sim flexarm_python
	@if ctest --test-dir $(BUILD_DIR) --output-on-failure -L docs; then \
	  echo "==> make docs-check: PASSED (the numbers README.md and docs/ quote match a re-run)"; \
	else \
	  echo "==> make docs-check: FAILED (see FILE:LINE above; fix the doc to the measured value)"; exit 1; \
	fi

# the Slurm test: only flexarm-sim is needed; the test's setup installs Debian's slurm-wlm and munge
slurm-deps:
	bash tools/slurm/test_slurm.sh --install-only

test-slurm: build-cli slurm-deps
	@if ctest --test-dir $(BUILD_DIR) --output-on-failure -L slurm; then \
	  echo "==> make test-slurm: PASSED (Slurm job array + merge on a one-node cluster, byte-identical to the unsharded sweep)"; \
	else \
	  echo "==> make test-slurm: FAILED (see the ctest output above)"; exit 1; \
	fi

test-sanitize: deps
	cmake --preset asan-ubsan
	cmake --build --preset asan-ubsan
	@if ctest --preset asan-ubsan; then \
	  echo "==> make test-sanitize: PASSED (unit tests under ASan + UBSan; install_and_consume excluded)"; \
	else \
	  echo "==> make test-sanitize: FAILED (see the ctest output above)"; exit 1; \
	fi

fuzz-deps:
	@$(MAKE) --no-print-directory deps DEB_PACKAGES="$(FUZZ_DEB_PACKAGES)"

fuzz: deps fuzz-deps
	tools/run_fuzzers.sh $(FUZZ_SECONDS)

validate: build
	@test -n "$(CONFIG)" || { echo "usage: make validate CONFIG=configs/default.yaml"; exit 1; }
	./$(BUILD_DIR)/flexarm-sim validate $(CONFIG)

demo: build-cli
	@test -x $(BUILD_DIR)/flexarm-sim || { echo "demo: $(BUILD_DIR)/flexarm-sim was not built (apps/flexarm-sim missing?)"; exit 1; }
	@test -f $(DEMO_CONFIG) || { echo "demo: $(DEMO_CONFIG) not found"; exit 1; }
	mkdir -p out
	./$(BUILD_DIR)/flexarm-sim run $(DEMO_CONFIG) -o out/$(DEMO_NAME).csv --profile out/$(DEMO_NAME)_profile.csv
	@if [ ! -f tools/plot_run.py ]; then \
	  echo "demo: tools/plot_run.py not found, skipping the plot"; \
	elif [ -x $(PYTHON) ] && $(PYTHON) -c 'import numpy, matplotlib' >/dev/null 2>&1; then \
	  echo "$(PYTHON) tools/plot_run.py out/$(DEMO_NAME).csv --profile out/$(DEMO_NAME)_profile.csv -o out/$(DEMO_NAME).png"; \
	  $(PYTHON) tools/plot_run.py out/$(DEMO_NAME).csv --profile out/$(DEMO_NAME)_profile.csv -o out/$(DEMO_NAME).png && \
	  echo "$(PYTHON) tools/plot_run.py out/$(DEMO_NAME).csv --figure all --profile out/$(DEMO_NAME)_profile.csv -o out/$(DEMO_NAME)" && \
	  $(PYTHON) tools/plot_run.py out/$(DEMO_NAME).csv --figure all --profile out/$(DEMO_NAME)_profile.csv -o out/$(DEMO_NAME); \
	else \
	  echo "demo: $(PYTHON) with numpy + matplotlib not available, skipping the plot"; \
	fi
	@echo "==> make demo: wrote out/$(DEMO_NAME).csv, out/$(DEMO_NAME)_profile.csv$$( [ -f out/$(DEMO_NAME).png ] && echo ', out/$(DEMO_NAME).png, out/$(DEMO_NAME)_fig3.png ... _fig5.png (the panels of the paper'"'"'s Figures 3-5)')"

paper: build
	bash tools/reproduce_paper.sh -j $(JOBS) -b $(BUILD_DIR) out/paper

clean:
	rm -rf $(BUILD_DIR) out build-sanitize build-fuzz
