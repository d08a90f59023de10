# SPDX-License-Identifier: GPL-3.0-or-later
cmake_minimum_required(VERSION 3.16)
project(sightline_kd CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# Only the C ABI is exported; everything else stays hidden.
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)

option(SIGHTLINE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

file(GLOB SIGHTLINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(sightline_kd SHARED ${SIGHTLINE_SOURCES})
target_include_directories(sightline_kd PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

# The same flags serve the Linux and the mingw-w64 build (see native/toolchains/).
# No -ffast-math: the watertight test and TA_B's plane comparisons rely on IEEE rules.
set(SIGHTLINE_FLAGS -O2 -fno-math-errno -fno-trapping-math -ffp-contract=off)
# -Wno-psabi: the 8-lane packet helpers pass 32-byte vectors, but are always inlined (lanes.h).
target_compile_options(sightline_kd PRIVATE ${SIGHTLINE_FLAGS} -Wall -Wextra -Wno-psabi)

find_package(Threads REQUIRED)
target_link_libraries(sightline_kd PRIVATE Threads::Threads)

if(SIGHTLINE_SANITIZE)
  target_compile_options(sightline_kd PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(sightline_kd PRIVATE -fsanitize=address,undefined)
endif()

# ThreadSanitizer, for `make check-threads` (the team's barrier, the parallel build).
option(SIGHTLINE_SANITIZE_THREADS "Build with ThreadSanitizer" OFF)
if(SIGHTLINE_SANITIZE_THREADS)
  target_compile_options(sightline_kd PRIVATE -fsanitize=thread -g)
  target_link_options(sightline_kd PRIVATE -fsanitize=thread)
endif()

if(WIN32)
  set_target_properties(sightline_kd PROPERTIES PREFIX "" OUTPUT_NAME sightline_kd)
  # -s: the static runtime's debug sections would triple the DLL (807 KB -> 255 KB stripped).
  target_link_options(sightline_kd PRIVATE -static -static-libgcc -static-libstdc++ -s)
endif()
