#!/usr/bin/env bash
# Every test: sets up cffdi if needed, then runs the C++ tests (ctest) in the build the
# editable install made, the C++ tests again under AddressSanitizer and UndefinedBehaviorSanitizer,
# a C++ consumer of the installed CMake package, the lint and stub checks, and pytest.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$CFFDI_REPO"
JOBS="$(nproc)"
step() { printf '\n==== %s\n' "$*"; }

step "ctest"
ctest --test-dir "$CFFDI_PY_BUILD_DIR" --output-on-failure -j "$JOBS"

step "ctest under address and undefined-behaviour sanitizers"
cmake -S . -B build/asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCFFDI_SANITIZE=ON \
  -DCFFDI_BUILD_PYTHON=OFF -DCFFDI_BUILD_TESTS=ON -DCFFDI_BUILD_EXAMPLES=ON >/dev/null
cmake --build build/asan -j "$JOBS"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build/asan --output-on-failure -j "$JOBS"
ASAN_OPTIONS=detect_leaks=1 build/asan/examples/closed_loop 5 1 >/dev/null
ASAN_OPTIONS=detect_leaks=1 build/asan/examples/closed_loop --active --fault dynamic_scene \
  --severity 0.35 3 5 >/dev/null

step "C++ package: install, then build the example against it with find_package(cffdi)"
# The editable install's build holds the Release library already: install its C++ component.
rm -rf build/prefix
cmake --install "$CFFDI_PY_BUILD_DIR" --component cpp --prefix "$PWD/build/prefix" >/dev/null
cmake -S examples -B build/example -G Ninja -DCMAKE_PREFIX_PATH="$PWD/build/prefix" >/dev/null
cmake --build build/example -j "$JOBS"
build/example/closed_loop 20 0 | tail -n 3
build/example/closed_loop --active --fault dynamic_scene --severity 0.35 5 5 | tail -n 4

step "ruff"
ruff check python tests benchmarks scenarios
ruff format --check python tests benchmarks scenarios

step "type stubs match the module"
python -m cffdi.stubs --check

step "pytest"
python -m pytest -q
