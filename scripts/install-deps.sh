#!/usr/bin/env bash
# install-deps.sh — installs the Debian packages siloflow needs, only those missing.
# Idempotent: a second run installs nothing. Needs root (or sudo) only when something
# is missing. Used by `make run`, `make test` and CI.
set -euo pipefail

packages=(
  build-essential cmake pkg-config   # compiler and build
  libgsl-dev                         # fitting, special functions, RNG
  libinih-dev                        # case files
  libcjson-dev                       # summary.json
  libhdf5-openmpi-dev                # checkpoints (the OpenMPI HDF5 that PETSc links: one HDF5 per process)
  petsc-dev                          # staggered grid (DMStag), linear solvers (KSP/PC, hypre, MUMPS)
  libopenmpi-dev openmpi-bin         # MPI for PETSc; mpirun for the 2-rank tests and runs
  libomp-dev                         # OpenMP runtime for clang builds (gcc brings libgomp)
  gnuplot-nox                        # figures (pngcairo terminal)
)
if [ "${SF_WITH_FUZZ:-0}" = 1 ]; then
  packages+=(clang libclang-rt-dev)  # libFuzzer and sanitizers for `make fuzz`
fi
if [ "${SF_WITH_SICONOS:-0}" = 1 ]; then  # `make bench` only
  packages+=(libsiconos-numerics-dev)  # bench/siconos_peer: Siconos' contact solvers as the peer of ours
fi
if [ "${SF_WITH_EXPERIMENTS:-0}" = 1 ]; then  # `make experiments` only
  packages+=(libsuitesparse-dev)     # experiments/contact_newton: UMFPACK, the sparse LU of the Newton lead
fi
if [ "${SF_WITH_LIGGGHTS:-0}" = 1 ]; then  # `make bench` only
  packages+=(liggghts)                 # bench/liggghts_peer: LIGGGHTS (soft-sphere DEM) as the peer of the sphere silo
fi
if [ "${SF_WITH_CI:-0}" = 1 ]; then  # the CI matrix (scripts/ci-matrix.sh)
  packages+=(clang                   # the clang builds (OpenMP from libomp-dev above)
             libclang-rt-dev         # clang's sanitizer runtimes (gcc's libasan/libubsan come with gcc)
             clang-format)           # scripts/check-format.sh
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "siloflow: installing missing Debian packages: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "siloflow: need root to install ${missing[*]} (run as root or install sudo)" >&2
    exit 1
  fi
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
