# The clang build (scripts/fuzz.sh configures it): libFuzzer harnesses under AddressSanitizer and
# UndefinedBehaviorSanitizer, and pldm_draw_hash, over the torch-free libraries compiled from the main build's own
# source lists (cmake/core_sources.cmake).
#   cmake -S test/fuzz -B build/fuzz -DCMAKE_CXX_COMPILER=clang++ [-DPLDM_MAIN_LIB_DIR=<devel>/lib]
#         [-DPLDM_MAIN_BIN_DIR=<devel>/lib/pldm]
# PLDM_MAIN_LIB_DIR (the GCC build's libraries) adds the checkpoint harness, which needs the model code;
# PLDM_MAIN_BIN_DIR (its tools) adds the torch-free test suites under ASan and UBSan.
cmake_minimum_required(VERSION 3.16)
project(pldm_fuzz CXX)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "test/fuzz needs clang for libFuzzer: configure with -DCMAKE_CXX_COMPILER=clang++")
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
get_filename_component(PLDM_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
include(${PLDM_ROOT}/cmake/core_sources.cmake)
list(TRANSFORM PLDM_CORE_SOURCES PREPEND ${PLDM_ROOT}/)
list(TRANSFORM PLDM_MUJOCO_SOURCES PREPEND ${PLDM_ROOT}/)

find_package(Eigen3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
find_package(mujoco REQUIRED)

function(pldm_core_library name)
  add_library(${name} STATIC ${ARGN})
  target_include_directories(${name} PUBLIC ${PLDM_ROOT}/include)
  target_link_libraries(${name} PUBLIC Eigen3::Eigen yaml-cpp fmt::fmt nlohmann_json::nlohmann_json
    PkgConfig::LIBZIP mujoco::mujoco ${CMAKE_DL_LIBS})
endfunction()

# Plain clang (no sanitizer, the main build's -O3): its draws must equal the GCC build's.
pldm_core_library(pldm_core_clang ${PLDM_CORE_SOURCES} ${PLDM_MUJOCO_SOURCES})
add_executable(pldm_draw_hash draw_hash.cpp)
target_link_libraries(pldm_draw_hash PRIVATE pldm_core_clang)

# Instrumented for libFuzzer (coverage), with ASan and UBSan; a finding aborts, which libFuzzer reports as a crash.
set(PLDM_FUZZ_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
pldm_core_library(pldm_core_fuzz ${PLDM_CORE_SOURCES})
target_compile_options(pldm_core_fuzz PRIVATE -fsanitize=fuzzer-no-link ${PLDM_FUZZ_FLAGS})
function(pldm_fuzzer name)
  add_executable(${name} ${name}.cpp ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PLDM_ROOT}/src)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer ${PLDM_FUZZ_FLAGS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer ${PLDM_FUZZ_FLAGS})
  target_link_libraries(${name} PRIVATE pldm_core_fuzz)
endfunction()
foreach(h fuzz_npz fuzz_config fuzz_layout fuzz_trials)
  pldm_fuzzer(${h})
endforeach()
# The torch-free suites (test/core, test/maze) under ASan and UBSan: the sanitizer run CI affords (the whole tree
# under sanitizers is `scripts/test.sh --sanitize`). Their tool tests run the GCC build's tools (PLDM_BIN_DIR).
find_package(GTest)
if(GTest_FOUND AND PLDM_MAIN_BIN_DIR)
  pldm_core_library(pldm_core_asan ${PLDM_CORE_SOURCES} ${PLDM_MUJOCO_SOURCES})
  target_compile_options(pldm_core_asan PRIVATE ${PLDM_FUZZ_FLAGS})
  foreach(suite core maze)
    file(GLOB sources CONFIGURE_DEPENDS ${PLDM_ROOT}/test/${suite}/*.cpp)
    add_executable(asan_test_${suite} ${sources})
    target_include_directories(asan_test_${suite} PRIVATE ${PLDM_ROOT}/test/core)
    target_compile_definitions(asan_test_${suite} PRIVATE PLDM_SOURCE_DIR="${PLDM_ROOT}" PLDM_BIN_DIR="${PLDM_MAIN_BIN_DIR}")
    target_compile_options(asan_test_${suite} PRIVATE ${PLDM_FUZZ_FLAGS})
    target_link_options(asan_test_${suite} PRIVATE ${PLDM_FUZZ_FLAGS})
    target_link_libraries(asan_test_${suite} PRIVATE pldm_core_asan GTest::gtest_main)
  endforeach()
endif()

# The checkpoint loader: its own source instrumented, the model code from the GCC build's libraries. The seed
# writer (test/fuzz/corpus/ is checked in; pldm_make_corpus writes it anew) needs them too.
if(PLDM_MAIN_LIB_DIR)
  find_package(Torch REQUIRED)
  pldm_fuzzer(fuzz_checkpoint ${PLDM_ROOT}/src/train/checkpoint.cpp)
  target_link_libraries(fuzz_checkpoint PRIVATE ${PLDM_MAIN_LIB_DIR}/libpldm_learning.so ${TORCH_LIBRARIES})
  set_target_properties(fuzz_checkpoint PROPERTIES BUILD_RPATH ${PLDM_MAIN_LIB_DIR})
  add_executable(pldm_make_corpus make_corpus.cpp)
  target_link_libraries(pldm_make_corpus PRIVATE pldm_core_clang ${PLDM_MAIN_LIB_DIR}/libpldm_learning.so
    ${TORCH_LIBRARIES})
  set_target_properties(pldm_make_corpus PROPERTIES BUILD_RPATH ${PLDM_MAIN_LIB_DIR})
endif()

# The bag-to-dataset converter's reader (rosbag).
find_package(catkin QUIET COMPONENTS rosbag nav_msgs geometry_msgs)
if(catkin_FOUND)
  pldm_fuzzer(fuzz_bag ${PLDM_ROOT}/src/ros/bag_stream.cpp)
  target_include_directories(fuzz_bag PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(fuzz_bag PRIVATE ${catkin_LIBRARIES})
endif()
