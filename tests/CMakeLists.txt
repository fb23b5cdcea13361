find_package(GTest REQUIRED)
include(GoogleTest)

# Where tests find ../shared/data (overridable with ISOPOINT_DATA at run time).
set(ISOPOINT_TEST_DATA "${CMAKE_SOURCE_DIR}/../shared/data")

function(isopoint_test name)
  add_executable(${name} ${name}.cpp ${ARGN})
  target_link_libraries(${name} PRIVATE isopoint_app_lib GTest::gtest GTest::gtest_main ZLIB::ZLIB PkgConfig::OIIO)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE ISOPOINT_TEST_DATA="${ISOPOINT_TEST_DATA}"
                                             ISOPOINT_EXE="$<TARGET_FILE:isopoint>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS ${name})
endfunction()

isopoint_test(solvers_test)
isopoint_test(fields_test)
isopoint_test(pss_test)
isopoint_test(occupancy_test)
isopoint_test(volumes_test)
isopoint_test(isolated_reader_test)
target_link_libraries(isolated_reader_test PRIVATE isopoint_test_fixtures)
isopoint_test(gpu_test)
isopoint_test(scene_test)
isopoint_test(twins_test)
isopoint_test(cell_scheme_test)
isopoint_test(slim_test)
isopoint_test(normal_estimation_test)
isopoint_test(cli_test)
add_dependencies(cli_test isopoint)
target_compile_definitions(cli_test PRIVATE ISOPOINT_CMAKE="${CMAKE_COMMAND}" ISOPOINT_BUILD_DIR="${CMAKE_BINARY_DIR}")
# Fixtures of the formats isopoint reads but does not write (MetaImage, DICOM via GDCM, VDB types).
add_library(isopoint_test_fixtures STATIC fixtures.cpp)
target_link_libraries(isopoint_test_fixtures PUBLIC isopoint_core PRIVATE gdcmMSFF OpenVDB::openvdb)
target_include_directories(isopoint_test_fixtures PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_definitions(isopoint_test_fixtures PRIVATE ISOPOINT_EXE="$<TARGET_FILE:isopoint>")
target_compile_options(isopoint_test_fixtures PRIVATE -Wno-deprecated-declarations)
if(ISOPOINT_SANITIZE)
  set_source_files_properties(fixtures.cpp PROPERTIES COMPILE_OPTIONS -fno-sanitize=alignment)  # TBB inside OpenVDB, as vdb.cpp
endif()
isopoint_test(formats_test)
target_link_libraries(formats_test PRIVATE isopoint_test_fixtures)
add_dependencies(formats_test isopoint)
isopoint_test(hostile_test)
target_link_libraries(hostile_test PRIVATE isopoint_test_fixtures)
add_dependencies(hostile_test isopoint)
isopoint_test(points_test)
target_link_libraries(points_test PRIVATE isopoint_test_fixtures)
isopoint_test(slim_file_test)
isopoint_test(robustness_test)
target_link_libraries(robustness_test PRIVATE isopoint_test_fixtures)
add_dependencies(robustness_test isopoint)
isopoint_test(registration_test)
isopoint_test(slim_render_test)
target_link_libraries(slim_render_test PRIVATE isopoint_test_fixtures)
add_dependencies(slim_render_test isopoint)
isopoint_test(extract_test)
target_link_libraries(extract_test PRIVATE isopoint_test_fixtures)
add_dependencies(extract_test isopoint)
isopoint_test(point_pss_test)
target_link_libraries(point_pss_test PRIVATE isopoint_test_fixtures)
add_dependencies(point_pss_test isopoint)
isopoint_test(view_test)
target_link_libraries(view_test PRIVATE isopoint_view_lib)
add_dependencies(view_test isopoint)

# libFuzzer targets, in the sanitizer build with clang: each runs as a test for a bounded time over
# the seed corpus in fuzz/corpus (new inputs it finds go to the build folder, not the repository).
if(ISOPOINT_SANITIZE AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  foreach(target nrrd metaimage nifti raw synthetic points slim registration vdb dicom)
    add_executable(fuzz_${target} fuzz/fuzz_${target}.cpp)
    target_link_libraries(fuzz_${target} PRIVATE isopoint_volumes)
    target_include_directories(fuzz_${target} PRIVATE ${CMAKE_SOURCE_DIR})
    target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    set(work ${CMAKE_CURRENT_BINARY_DIR}/fuzz_corpus/${target})
    file(MAKE_DIRECTORY ${work})
    # VDB and DICOM inputs go through the worker process: a worker stuck on an input is stopped
    # by its own limits (20 s of CPU time, or 20 s without progress), which libFuzzer must outwait.
    set(timeout 10)
    if(target STREQUAL "vdb" OR target STREQUAL "dicom")
      set(timeout 60)
    endif()
    add_test(NAME fuzz.${target}
             COMMAND fuzz_${target} -max_total_time=${ISOPOINT_FUZZ_SECONDS} -timeout=${timeout} -rss_limit_mb=2048
                     -print_final_stats=1 ${work} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${target})
    set_tests_properties(fuzz.${target} PROPERTIES LABELS fuzz TIMEOUT 300)
  endforeach()
  target_link_libraries(fuzz_slim PRIVATE ZLIB::ZLIB)  # it reseals mutated files with zlib's CRC-32
elseif(ISOPOINT_SANITIZE)
  message(STATUS "isopoint: fuzz targets need clang (CXX=clang++); this sanitizer build has none")
endif()

# share/sanitize.sh builds this one target, so make can run its parts in parallel (a list of
# --target names is built one after the other).
if(ISOPOINT_SANITIZE)
  add_custom_target(sanitize_targets)
  add_dependencies(sanitize_targets isopoint solvers_test fields_test pss_test occupancy_test volumes_test
                   isolated_reader_test formats_test hostile_test cli_test points_test slim_file_test slim_test registration_test
                   extract_test point_pss_test)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    add_dependencies(sanitize_targets fuzz_nrrd fuzz_metaimage fuzz_nifti fuzz_raw fuzz_synthetic fuzz_points fuzz_slim fuzz_registration fuzz_vdb fuzz_dicom)
  endif()
endif()
