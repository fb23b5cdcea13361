#!/usr/bin/env bash
# The sanitizer half of the test command (README "The two commands"): builds isopoint and its
# non-GL unit tests with clang, AddressSanitizer and UndefinedBehaviorSanitizer in build-asan,
# runs them, then runs each libFuzzer target for ISOPOINT_FUZZ_SECONDS (default 30) seconds.
# Without clang it says so and stops with an error: CI installs clang through share/setup.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
command -v clang++ >/dev/null || { echo "sanitize: clang++ is missing (share/setup.sh installs it)" >&2; exit 1; }
seconds="${ISOPOINT_FUZZ_SECONDS:-30}"
CC=clang CXX=clang++ cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DISOPOINT_SANITIZE=ON \
  -DISOPOINT_FUZZ_SECONDS="$seconds" >/dev/null
cmake --build build-asan -j2 --target sanitize_targets  # tests/CMakeLists.txt: the executables below
# Mesa's llvmpipe (the renders in formats_test and cli_test) keeps allocations until exit: its
# leaks, and only its, are suppressed. Any sanitizer report fails the test that caused it.
export ASAN_OPTIONS="abort_on_error=0:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1"
export LSAN_OPTIONS="suppressions=$PWD/tests/sanitizer/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
labels="solvers_test|fields_test|pss_test|occupancy_test|volumes_test|isolated_reader_test|formats_test|hostile_test|cli_test|points_test|slim_file_test|slim_test|registration_test|extract_test|point_pss_test|patch_files_test|patch_sampling_test|fuzz"
# The bench test is a throughput run of the code the render tests cover: left to the release run.
# So are the pre-sampling's teapot-scale property checks (20-30 s each under ASan): the same code
# runs under the sanitizers in their small cases, in one whole teapot and in fuzz_patches' parses.
heavy='^Cli\.Bench|^Metrics/PresampleUnderMetric\.(PrefixCoversTheSurface|PrefixForIsTheSmallestPrefix|PrefixRadiiAreNonIncreasingAndEndAtD0|CollapsedEdgesDoNotRunAway)/'
# The tooth's extraction and its point PSS (51 s and 32 s under ASan) likewise: the sphere's and
# the torus's extraction and the bunny's point PSS run the same code under the sanitizers.
heavy+='|^Extract\.ToothPointsLieOnThePssRenderSurface$|^PointPss\.ToothSamplesLieOnThePointPssOfThemselves$'
heavy+='|^Metrics/PresampleUnderMetric\.TeapotHasNoNaNAndNoRepeatedSample/(Domain|Surface)( |$)|^Presample\.(LocalMetricSpreadsTheSamplesOnTheSurface|SurfaceMetricsNeedFewerSamples|TeapotMatchesThePapersDensity)$'
ctest --test-dir build-asan -j2 --output-on-failure -L "^($labels)\$" -E "$heavy"
