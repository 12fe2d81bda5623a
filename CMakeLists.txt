cmake_minimum_required(VERSION 3.16)
project(eocal VERSION 0.2.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(EOCAL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(EOCAL_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(EOCAL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(EOCAL_FUZZ "Build the libFuzzer targets (clang; see scripts/fuzz)" OFF)
option(EOCAL_BUILD_PYTHON "Build the eocal Python module when pybind11 and Python are found" ON)

# The tests and benchmarks exercise internal pieces (lib/src), which a shared libeocal does not
# export: they are built with the static library (scripts/check-shared checks a shared build).
if(BUILD_SHARED_LIBS AND (EOCAL_BUILD_TESTS OR EOCAL_BUILD_BENCHMARKS))
  message(STATUS "eocal: BUILD_SHARED_LIBS=ON: tests and benchmarks are not built")
  set(EOCAL_BUILD_TESTS OFF)
  set(EOCAL_BUILD_BENCHMARKS OFF)
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(gflags REQUIRED)
find_package(glog REQUIRED)
include(EocalFindGeographicLib)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")

add_compile_options(-Wall -Wextra -Wpedantic)

# A standard hardened build, as the distribution builds its packages (dpkg-buildflags with
# hardening=+all): position-independent executables, full RELRO with immediate binding, the
# stack protector and stack-clash protection, FORTIFY_SOURCE in optimised builds.
option(EOCAL_HARDENING "Build with the distribution's hardening flags (PIE, RELRO, BIND_NOW, ...)" ON)
if(EOCAL_HARDENING)
  include(CheckPIESupported)
  check_pie_supported()
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  add_compile_options(-fstack-protector-strong -fstack-clash-protection -Wformat
                      -Werror=format-security)
  if(NOT EOCAL_SANITIZE AND NOT EOCAL_FUZZ)
    add_compile_options($<$<NOT:$<CONFIG:Debug>>:-D_FORTIFY_SOURCE=2>)
  endif()
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
    add_compile_options(-fcf-protection)
  endif()
  add_link_options(LINKER:-z,relro LINKER:-z,now)
endif()
# Under AddressSanitizer Eigen switches to its own aligned allocator (Memory.h checks
# __SANITIZE_ADDRESS__), which would mismatch the Eigen matrices that the (unsanitized) Ceres
# library allocates and ours free: keep glibc's 16-byte-aligned malloc, as Ceres was built.
if(EOCAL_SANITIZE OR EOCAL_FUZZ)
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()
if(EOCAL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(EOCAL_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(lib)
add_subdirectory(apps)

# The Python module (pybind11; docs/python.md). Not under the sanitizers or the fuzzer: the
# interpreter would need their runtimes preloaded.
if(EOCAL_BUILD_PYTHON AND NOT EOCAL_SANITIZE AND NOT EOCAL_FUZZ)
  # Debian's interpreter, whose packages (numpy, pytest) the module and its tests use, unless
  # another is given with -DPython_EXECUTABLE=...
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python COMPONENTS Interpreter Development.Module)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG QUIET)
  if(Python_FOUND AND pybind11_FOUND)
    set(EOCAL_PYTHON_MODULE ON)
    add_subdirectory(python)
  else()
    message(STATUS "eocal: the Python module is not built (pybind11-dev and python3-dev needed)")
  endif()
endif()

if(EOCAL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(EOCAL_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(EOCAL_FUZZ)
  add_subdirectory(fuzz)
endif()

# Package: find_package(eocal) + eocal::eocal.
include(CMakePackageConfigHelpers)
set(EOCAL_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/eocal")
configure_package_config_file(cmake/eocalConfig.cmake.in
  "${CMAKE_CURRENT_BINARY_DIR}/eocalConfig.cmake" INSTALL_DESTINATION "${EOCAL_CMAKE_DIR}")
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/eocalConfigVersion.cmake"
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/eocalConfig.cmake"
  "${CMAKE_CURRENT_BINARY_DIR}/eocalConfigVersion.cmake"
  cmake/EocalFindGeographicLib.cmake DESTINATION "${EOCAL_CMAKE_DIR}")
install(EXPORT eocalTargets NAMESPACE eocal:: DESTINATION "${EOCAL_CMAKE_DIR}")
