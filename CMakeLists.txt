cmake_minimum_required(VERSION 3.22)
project(isopoint VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# `cmake --install build --prefix P`: bin/isopoint, its libraries in lib/ (found through a
# relative RPATH) and share/isopoint/shaders, found relative to the executable: the tree works
# wherever it is moved, with no source tree beside it.
include(GNUInstallDirs)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

option(ISOPOINT_BUILD_TESTS "Build the test suite" ON)
# The sanitizer build (share/sanitize.sh): AddressSanitizer + UndefinedBehaviorSanitizer on all of
# isopoint's code; with clang also coverage for libFuzzer and the fuzz targets in tests/fuzz.
option(ISOPOINT_SANITIZE "Build with ASan + UBSan (and, with clang, the libFuzzer targets)" OFF)
set(ISOPOINT_FUZZ_SECONDS 30 CACHE STRING "How long each fuzz target runs as a test")
if(ISOPOINT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    add_compile_options(-fsanitize=fuzzer-no-link)
  endif()
endif()

# --- dependencies (Debian 12 packages; see README "Dependencies") -----------------------------
find_package(glm REQUIRED)
find_package(TBB CONFIG REQUIRED)            # must precede OpenVDB's find-module
list(APPEND CMAKE_MODULE_PATH "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB")
find_package(OpenVDB REQUIRED)
find_package(ZLIB REQUIRED)
# GDCM reads DICOM series. Debian's config names the gdcm command-line tools (libgdcm-tools),
# which isopoint does not need: CMake warns about them and carries on.
find_package(GDCM REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
# OpenImageIO through pkg-config: Debian's CMake config insists on the command-line tools
# (openimageio-tools) and names /usr/include/opencv4, neither of which isopoint needs.
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
pkg_check_modules(EGL IMPORTED_TARGET egl)
find_package(Threads REQUIRED)

# --- GL loader generated at build time from Debian's python3-glad (glad 2) ------------------
find_program(GLAD_EXECUTABLE glad REQUIRED)
set(GLAD_DIR ${CMAKE_BINARY_DIR}/glad)
add_custom_command(
  OUTPUT ${GLAD_DIR}/src/gl.c ${GLAD_DIR}/include/glad/gl.h
  COMMAND ${GLAD_EXECUTABLE} --quiet --api gl:core=4.5
          --out-path ${GLAD_DIR} --reproducible c
  COMMENT "Generating the GL 4.5 core loader with glad")
add_library(isopoint_glad STATIC ${GLAD_DIR}/src/gl.c)
target_include_directories(isopoint_glad PUBLIC ${GLAD_DIR}/include)
set_target_properties(isopoint_glad PROPERTIES POSITION_INDEPENDENT_CODE ON)

set(ISOPOINT_WARNINGS -Wall -Wextra)

# --- core: math and algorithms, no GL, no files ----------------------------------------------
add_library(isopoint_core
  core/grid.cpp core/atomic_file.cpp core/shapes.cpp core/phantom.cpp core/fields.cpp core/camera.cpp core/patient_space.cpp core/colour_maps.cpp core/value_colouring.cpp core/compositing.cpp core/overlays.cpp
  core/noise.cpp core/huge_pages.cpp core/occupancy.cpp core/pss.cpp core/cell_fits.cpp core/ray_extract.cpp core/metrics.cpp core/shading.cpp core/raycast.cpp
  core/point_cloud.cpp core/solvers.cpp core/scene.cpp core/kd_tree.cpp core/slim_fit.cpp core/slim_blend.cpp core/slim_lod.cpp
  core/slim_sampler.cpp core/slim_render.cpp core/slim_crests.cpp core/normal_estimation.cpp core/point_pss.cpp
  core/chebyshev_distance.cpp core/patches.cpp core/teapot.cpp core/patch_sampling.cpp core/spline_select.cpp)
target_include_directories(isopoint_core PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(isopoint_core PUBLIC glm::glm TBB::tbb Threads::Threads)
target_compile_options(isopoint_core PRIVATE ${ISOPOINT_WARNINGS})

# --- volumes: file formats and synthetic specs -----------------------------------------------
add_library(isopoint_volumes
  volumes/load.cpp volumes/source.cpp volumes/raw.cpp volumes/nrrd.cpp volumes/nifti.cpp volumes/metaimage.cpp volumes/vdb.cpp
  volumes/dicom.cpp volumes/isolated_reader.cpp volumes/reader_worker.cpp volumes/worker_protocol.cpp
  volumes/synthetic.cpp volumes/gzip.cpp volumes/writers.cpp volumes/scenes.cpp volumes/input_file.cpp
  volumes/points.cpp volumes/ply.cpp volumes/point_text.cpp volumes/synthetic_points.cpp volumes/slim_file.cpp volumes/registration.cpp volumes/colour_table.cpp
  volumes/patch_files.cpp)
target_link_libraries(isopoint_volumes PUBLIC isopoint_core PRIVATE OpenVDB::openvdb ZLIB::ZLIB gdcmMSFF)
target_compile_options(isopoint_volumes PRIVATE ${ISOPOINT_WARNINGS} -Wno-deprecated-declarations)
if(ISOPOINT_SANITIZE)
  # OpenVDB's trees hold TBB concurrent_hash_maps, whose iterators cast tagged pointers (0x3):
  # UBSan's alignment check fires inside TBB's header. Off for the one file that instantiates them.
  set_source_files_properties(volumes/vdb.cpp PROPERTIES COMPILE_OPTIONS -fno-sanitize=alignment)
endif()

# --- gpu: the GL backend ---------------------------------------------------------------------
add_library(isopoint_gpu
  gpu/context.cpp gpu/point_rule.cpp gpu/objects.cpp gpu/program.cpp gpu/volume_textures.cpp gpu/frame_targets.cpp
  gpu/pss_slice_method.cpp gpu/pss_cell_method.cpp gpu/point_pss_method.cpp gpu/point_pss_passes.cpp gpu/raycast_method.cpp gpu/mesh_method.cpp gpu/shading.cpp gpu/renderer.cpp
  gpu/camera_block.cpp gpu/frame_passes.cpp gpu/point_splat_method.cpp gpu/slim_method.cpp gpu/depth_pyramid.cpp gpu/ball_sprite.cpp gpu/kernel_probe.cpp gpu/lattice_probe.cpp gpu/pss_program.cpp gpu/ray_march.cpp
  gpu/spline_method.cpp)
target_link_libraries(isopoint_gpu PUBLIC isopoint_core isopoint_glad PRIVATE PkgConfig::OSMESA ${CMAKE_DL_LIBS})
if(EGL_FOUND)
  target_link_libraries(isopoint_gpu PRIVATE PkgConfig::EGL)
  target_compile_definitions(isopoint_gpu PRIVATE ISOPOINT_HAVE_EGL=1)
endif()
# The source tree's share/, for running from the build folder; an installed tree uses its own.
target_compile_definitions(isopoint_gpu PUBLIC ISOPOINT_SHARE_DIR="${CMAKE_SOURCE_DIR}/share"
                                               ISOPOINT_INSTALLED_SHARE="${CMAKE_INSTALL_DATADIR}/isopoint")
target_compile_options(isopoint_gpu PRIVATE ${ISOPOINT_WARNINGS})

# --- app: the isopoint executable ------------------------------------------------------------
add_library(isopoint_app_lib app/report.cpp app/image_output.cpp app/render_command.cpp app/method_registry.cpp app/slim_command.cpp app/extract_command.cpp app/options.cpp
  app/bench_command.cpp app/plot.cpp app/volume_commands.cpp)
target_link_libraries(isopoint_app_lib PUBLIC isopoint_volumes isopoint_gpu PkgConfig::OIIO CLI11::CLI11)
target_compile_options(isopoint_app_lib PRIVATE ${ISOPOINT_WARNINGS})
# The viewer: a GLFW window and a Dear ImGui panel (Debian's libimgui-dev carries the GLFW and
# OpenGL3 backends in its static library).
pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
add_library(isopoint_view_lib gpu/window_context.cpp app/view_camera.cpp app/view_script.cpp app/view_refiner.cpp
  app/view_panel.cpp app/view_command.cpp)
target_link_libraries(isopoint_view_lib PUBLIC isopoint_app_lib PRIVATE PkgConfig::GLFW PkgConfig::IMGUI ${CMAKE_DL_LIBS})
target_compile_options(isopoint_view_lib PRIVATE ${ISOPOINT_WARNINGS})
add_executable(isopoint app/main.cpp)
target_link_libraries(isopoint PRIVATE isopoint_app_lib isopoint_view_lib)
# The worker the trusting readers run in (volumes/isolated_reader.h), a program of its own so that
# it starts fresh: beside isopoint in the build, in libexec/isopoint when installed.
add_executable(isopoint-reader app/reader_main.cpp)
target_link_libraries(isopoint-reader PRIVATE isopoint_volumes)
target_compile_options(isopoint-reader PRIVATE ${ISOPOINT_WARNINGS})
set_target_properties(isopoint-reader PROPERTIES INSTALL_RPATH "$ORIGIN/../../${CMAKE_INSTALL_LIBDIR}")
add_dependencies(isopoint isopoint-reader)
target_compile_definitions(isopoint_volumes PRIVATE ISOPOINT_READER_PROGRAM="$<TARGET_FILE:isopoint-reader>"
                                                    ISOPOINT_INSTALLED_LIBEXEC="${CMAKE_INSTALL_LIBEXECDIR}/isopoint")
install(TARGETS isopoint-reader RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/isopoint)

install(TARGETS isopoint isopoint_core isopoint_volumes isopoint_gpu isopoint_app_lib isopoint_view_lib
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY share/shaders DESTINATION ${CMAKE_INSTALL_DATADIR}/isopoint)

if(ISOPOINT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
