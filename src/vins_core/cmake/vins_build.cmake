# Build settings and target helpers of the VINS-Stereo C++ packages (vins_core exports this file to every package
# that finds it through catkin; vins_core includes it directly): C++17, Release unless told, the same warnings,
# one program per source file of a folder, and one gtest binary per test/*_test.cpp.

macro(vins_cxx_defaults)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release)
  endif()
  add_compile_options(-Wall -Wextra -Wno-unused-parameter)
  vins_arch_flags()
endmacro()

# -march=<VINS_ARCH> for every package: "native" (default) lets Eigen use the build machine's AVX2/FMA (the back end
# 0.86x the CPU on this VM, docs/benchmarks.md "Build for the machine"); "" keeps the compiler's generic target, for
# binaries that run on another machine. Eigen's alignment follows the flags (32 bytes with AVX), so:
# - all packages must agree, since Eigen members cross them: vins_core exports its value (vins_arch.cmake) and a
#   package configured with another one stops here;
# - no Eigen object may cross into Debian's libceres (built for SSE, 16 bytes): it would free or align it otherwise.
#   The public API we use passes double* only; ceres::GradientChecker's ProbeResults (Eigen matrices) is the one
#   exception, so the gtests probe without it (factors_test.cpp). EIGEN_MAX_ALIGN_BYTES=16 does not help: Eigen 3.4
#   still allocates at 32 under AVX.
macro(vins_arch_flags)
  if(DEFINED VINS_CORE_ARCH)
    if(DEFINED VINS_ARCH AND NOT "${VINS_ARCH}" STREQUAL "${VINS_CORE_ARCH}")
      message(FATAL_ERROR "VINS_ARCH '${VINS_ARCH}' differs from vins_core's '${VINS_CORE_ARCH}': Eigen types "
        "would have another layout in ${PROJECT_NAME}; build all packages with the same -DVINS_ARCH")
    endif()
    set(VINS_ARCH "${VINS_CORE_ARCH}")
  elseif(NOT DEFINED VINS_ARCH)
    set(VINS_ARCH "native" CACHE STRING "-march of the VINS-Stereo packages (empty: the compiler's default)")
  endif()
  if(NOT "${VINS_ARCH}" STREQUAL "")
    add_compile_options(-march=${VINS_ARCH})
  endif()
endmacro()

# The install RPATH of target (when given) and its installation: programs into the package's bin folder,
# libraries into its lib folder.
function(vins_install_target target rpath)
  if(rpath)
    set_target_properties(${target} PROPERTIES INSTALL_RPATH "${rpath}")
  endif()
  install(TARGETS ${target} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
endfunction()

# vins_add_programs(GLOB <pattern> [SUFFIX <s>] LIBS <libs...> [RPATH <rpath>]): an installed executable per file
# matching the pattern, named after the file without SUFFIX (e.g. "_main").
function(vins_add_programs)
  cmake_parse_arguments(P "" "GLOB;SUFFIX;RPATH" "LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${P_GLOB})
  foreach(src ${sources})
    get_filename_component(exe ${src} NAME_WE)
    if(P_SUFFIX)
      string(REGEX REPLACE "${P_SUFFIX}$" "" exe ${exe})
    endif()
    add_executable(${exe} ${src})
    target_link_libraries(${exe} ${P_LIBS})
    vins_install_target(${exe} "${P_RPATH}")
  endforeach()
endfunction()

# vins_add_gtests(LIBS <libs...> [TARGETS <var>]): <project>_<file>_gtest per test/*_test.cpp, into
# build/<project>/gtest (scripts/run_tests.sh runs them), with VINS_SOURCE_DIR set to the repository's src/.. .
# TARGETS names a variable that receives the targets, for package-specific additions.
function(vins_add_gtests)
  cmake_parse_arguments(T "" "TARGETS" "LIBS" ${ARGN})
  set(targets "")
  if(CATKIN_ENABLE_TESTING)
    find_package(GTest REQUIRED)
    file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*_test.cpp)
    foreach(src ${sources})
      get_filename_component(name ${src} NAME_WE)
      set(tgt ${PROJECT_NAME}_${name}_gtest)
      add_executable(${tgt} ${src})
      target_link_libraries(${tgt} ${T_LIBS} GTest::gtest GTest::gtest_main pthread)
      target_compile_definitions(${tgt} PRIVATE VINS_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../..")
      set_target_properties(${tgt} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/gtest)
      list(APPEND targets ${tgt})
    endforeach()
  endif()
  if(T_TARGETS)
    set(${T_TARGETS} ${targets} PARENT_SCOPE)
  endif()
endfunction()

# vins_add_shell_library(<name> LIBS <libs...> [RPATH <rpath>]): the thin ROS shell of a package, every
# src/ros/*.cpp but the *_main.cpp programs, as an installed library (nodelets and nodes link it).
function(vins_add_shell_library name)
  cmake_parse_arguments(L "" "RPATH" "LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/ros/*.cpp)
  list(FILTER sources EXCLUDE REGEX ".*_main\\.cpp$")
  if(NOT sources)
    return()
  endif()
  add_library(${name} ${sources})
  target_include_directories(${name} PUBLIC include ${catkin_INCLUDE_DIRS})
  target_link_libraries(${name} ${L_LIBS})
  vins_install_target(${name} "${L_RPATH}")
endfunction()
