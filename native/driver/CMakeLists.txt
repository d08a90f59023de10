# SPDX-License-Identifier: GPL-3.0-or-later
# The cross-platform test driver: one source, built for linux-x64 and (with
# ../toolchains/mingw-w64-x86_64.cmake) for windows-x64. It loads the library at run time,
# so it does not link against it.
cmake_minimum_required(VERSION 3.16)
project(sl_driver CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

add_executable(sl_driver main.cpp corpus.cpp loader.cpp results.cpp)
target_include_directories(sl_driver PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../include)
# The library's floating-point flags (native/CMakeLists.txt), so the corpus is built under the
# same rules on both targets: no FMA contraction, no fast-math.
target_compile_options(sl_driver PRIVATE -O2 -fno-math-errno -fno-trapping-math -ffp-contract=off -Wall -Wextra)

if(WIN32)
  # A single .exe that needs no mingw runtime DLL under Wine.
  target_link_options(sl_driver PRIVATE -static -static-libgcc -static-libstdc++)
else()
  target_link_libraries(sl_driver PRIVATE ${CMAKE_DL_LIBS})
endif()
