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
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

isopoint_test(solvers_test)
isopoint_test(fields_test)
isopoint_test(pss_test)
isopoint_test(occupancy_test)
isopoint_test(volumes_test)
isopoint_test(gpu_test)
isopoint_test(cli_test)
add_dependencies(cli_test isopoint)
isopoint_test(view_test)
target_link_libraries(view_test PRIVATE isopoint_view_lib)
add_dependencies(view_test isopoint)
