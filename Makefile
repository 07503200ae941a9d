# siloflow — top-level commands. The two set-up commands of the README:
#   make run    installs missing Debian packages, builds (Release), runs the default case
#   make test   same set-up, then the whole CTest suite
# Also: make bench, make validate (slow tier), make experiments, make install, make fuzz,
# make test-asan.
BUILD     ?= build
JOBS      ?= $(shell nproc)
PREFIX    ?= /usr/local
CASE      ?= continuum-2d
FUZZ_SECONDS ?= 60
CMAKE_FLAGS ?=

.PHONY: all deps build run test test-asan validate bench experiments install fuzz clean

all: build

deps:
	@./scripts/install-deps.sh

$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DSF_WERROR=ON -DCMAKE_INSTALL_PREFIX=$(PREFIX) $(CMAKE_FLAGS)

build: deps $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS)

run: build
	./scripts/run-default.sh $(BUILD)/siloflow $(CASE)

# Tests run two at a time on two cores: OpenMP threads that spin while they wait would
# steal the other test's core (passive waiting costs nothing when the machine is idle).
test test-asan validate: export OMP_WAIT_POLICY = passive

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# The fast tests again, built with AddressSanitizer and UndefinedBehaviorSanitizer; OpenMPI's
# and PETSc's own process-lifetime allocations are suppressed (scripts/lsan-mpi.supp).
test-asan: deps
	cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSF_WERROR=ON -DSF_SANITIZE=ON -DSF_BENCH=OFF
	cmake --build build-asan -j $(JOBS)
	cd build-asan && ASAN_OPTIONS=detect_leaks=1 OMPI_MCA_mca_base_component_disable_dlclose=1 \
	  LSAN_OPTIONS=suppressions=$(CURDIR)/scripts/lsan-mpi.supp:print_suppressions=0:fast_unwind_on_malloc=0 \
	  ctest --output-on-failure -j $(JOBS) -L fast

# The slow validation tier (Ghia Re = 1000, the 256-cell convergence run, ...).
validate: deps
	cmake -S . -B build-validate -DCMAKE_BUILD_TYPE=Release -DSF_WERROR=ON -DSF_SLOW_TESTS=ON
	cmake --build build-validate -j $(JOBS)
	cd build-validate && ctest --output-on-failure -L slow

# The benchmarks also compare the contact solver with Siconos numerics (bench/siconos_peer, built
# only where libsiconos-numerics-dev is installed) and the sphere silo with LIGGGHTS
# (bench/liggghts_peer, built only where liggghts is installed): installed here, reconfigured
# to find them.
bench: build
	@SF_WITH_SICONOS=1 SF_WITH_LIGGGHTS=1 ./scripts/install-deps.sh
	cmake $(BUILD) >/dev/null
	cmake --build $(BUILD) -j $(JOBS)
	./scripts/run-bench.sh $(BUILD)

# Research programs (experiments/), not part of the product: built into BUILD/experiments
# (contact_newton needs SuiteSparse's UMFPACK, installed here).
experiments: deps $(BUILD)/CMakeCache.txt
	@SF_WITH_EXPERIMENTS=1 ./scripts/install-deps.sh
	cmake -S . -B $(BUILD) -DSF_EXPERIMENTS=ON
	cmake --build $(BUILD) -j $(JOBS)

install: build
	cmake -S . -B $(BUILD) -DCMAKE_INSTALL_PREFIX=$(PREFIX)
	cmake --build $(BUILD) -j $(JOBS)
	cmake --install $(BUILD)

fuzz:
	SF_WITH_FUZZ=1 ./scripts/install-deps.sh
	CC=clang cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSF_FUZZ=ON -DSF_BENCH=OFF
	cmake --build build-fuzz -j $(JOBS)
	./scripts/run-fuzz.sh build-fuzz $(FUZZ_SECONDS)

clean:
	rm -rf $(BUILD) build-asan build-validate build-fuzz build-ci-*
