# Quick start: `make demo` and `make test` do all the set-up on a fresh Debian 12 machine.
BUILD ?= build
JOBS ?= $(shell nproc)

.PHONY: deps build build-app demo test test-sanitize fuzz bench format clean python
ASAN_BUILD ?= build-asan
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 60

deps:
	@bash scripts/install_deps.sh

$(BUILD)/CMakeCache.txt: | deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release

build: deps $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j$(JOBS)

# The command-line tool alone (no tests, no benchmarks): all the demo runs.
build-app: deps $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j$(JOBS) --target fcgrasp

demo: build-app
	@bash scripts/demo.sh $(BUILD)

test: build
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS)

# The Python module into /usr/local/lib/python3.X/dist-packages (no pip: Debian's Python is
# externally managed); or use it in place with PYTHONPATH=build/python.
python: build
	cmake --install $(BUILD) --component python

# AddressSanitizer + UndefinedBehaviorSanitizer (gcc) over the tests of our own input handling and
# of the search on small cases (few points, D <= 2): the CLI bad-input corpus, the degenerate
# inputs, the PCD/depth/scan/mesh readers and the grasp kernels. The stage tests and the large
# end-to-end runs are left to `make test`: on 2 cores an ASan build of everything takes most of
# an hour, these targets about a third of that.
SANITIZE_TESTS ?= test_bad_inputs test_degenerate_inputs test_cli test_pcd_io test_depth \
	test_scan test_triangle_mesh test_source_ply test_traversal test_spanning test_enumeration \
	test_certificate test_force_closure test_search test_search_limits test_property test_hand
test-sanitize: deps
	cmake -S . -B $(ASAN_BUILD) -DCMAKE_BUILD_TYPE=Release -DFCGRASP_SANITIZE=ON \
		-DFCGRASP_BUILD_BENCHMARKS=OFF
	cmake --build $(ASAN_BUILD) -j$(JOBS) --target fcgrasp $(SANITIZE_TESTS)
	cd $(ASAN_BUILD) && \
		ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1 \
		LSAN_OPTIONS=suppressions=$(CURDIR)/tests/sanitize.supp:print_suppressions=0 \
		UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
		ctest --output-on-failure -j$(JOBS) \
		-L "^($$(echo $(SANITIZE_TESTS) | tr ' ' '|'))$$" --no-tests=error

# libFuzzer targets (clang) for our validation in front of PCL, OpenCV and yaml-cpp; each runs
# FUZZ_SECONDS, seeded from tests/bad_inputs and samples. Crashes go to $(FUZZ_BUILD)/crashes/.
fuzz:
	@bash scripts/install_deps.sh --fuzz
	CC=clang CXX=clang++ cmake -S . -B $(FUZZ_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo \
		-DFCGRASP_FUZZ=ON -DFCGRASP_BUILD_TESTS=OFF -DFCGRASP_BUILD_BENCHMARKS=OFF
	cmake --build $(FUZZ_BUILD) -j$(JOBS) --target fuzz_pcd fuzz_depth fuzz_config
	bash fuzz/run.sh $(FUZZ_BUILD) $(FUZZ_SECONDS)

bench: build
	$(BUILD)/bin/fcgrasp bench paper-tables --runs 3 --rows 400 800 1200
	python3 scripts/bench_kernels.py $(BUILD)
	bash scripts/bench_depth_peers.sh $(BUILD) 5

format:
	git ls-files '*.cpp' '*.hpp' | xargs clang-format -i

clean:
	rm -rf $(BUILD)
