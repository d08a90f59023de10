# SPDX-License-Identifier: GPL-3.0-or-later
# Cross-compile for windows-x64 with Debian's mingw-w64 (package g++-mingw-w64-x86-64).
#   cmake -S native -B build/windows -DCMAKE_TOOLCHAIN_FILE=native/toolchains/mingw-w64-x86_64.cmake
# The -posix variant is required: only it implements std::thread (through winpthreads, which
# the WIN32 branch of native/CMakeLists.txt links statically).
set(CMAKE_SYSTEM_NAME Windows)
set(CMAKE_SYSTEM_PROCESSOR x86_64)

set(SIGHTLINE_MINGW_TRIPLE x86_64-w64-mingw32)
set(CMAKE_C_COMPILER ${SIGHTLINE_MINGW_TRIPLE}-gcc-posix)
set(CMAKE_CXX_COMPILER ${SIGHTLINE_MINGW_TRIPLE}-g++-posix)
set(CMAKE_RC_COMPILER ${SIGHTLINE_MINGW_TRIPLE}-windres)
set(CMAKE_OBJDUMP ${SIGHTLINE_MINGW_TRIPLE}-objdump)

# Look for headers and libraries only in the mingw sysroot, programs only on the host.
set(CMAKE_FIND_ROOT_PATH /usr/${SIGHTLINE_MINGW_TRIPLE})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
