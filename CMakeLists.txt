# The compiled core of wbc: one Python extension, wbc._core, built from every src/*.cpp when the
# package is installed (scikit-build-core runs this file; see [tool.scikit-build] in
# pyproject.toml), against the C++ libraries that the installed `pin` wheel ships.
cmake_minimum_required(VERSION 3.18...3.31)

# The language is enabled after a check, so that a missing compiler says what to install
# instead of CMake's own "No CMAKE_CXX_COMPILER could be found".
project(wbc_core LANGUAGES NONE)

set(WBC_INSTALL_HINT
    "wbc needs a C++17 compiler, CMake >= 3.18 and the Python headers to build wbc._core; \
on Debian or Ubuntu: apt-get install g++ cmake python3-dev")

include(CheckLanguage)
check_language(CXX)
if(NOT CMAKE_CXX_COMPILER)
  message(FATAL_ERROR "No working C++ compiler was found (CXX=$ENV{CXX}).\n${WBC_INSTALL_HINT}")
endif()
enable_language(CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.10 COMPONENTS Interpreter Development.Module)
if(NOT Python_FOUND OR NOT Python_Development.Module_FOUND)
  message(FATAL_ERROR
    "The headers of Python ${Python_VERSION} (Python.h) were not found.\n${WBC_INSTALL_HINT}")
endif()

# nanobind comes from the build requirements (pyproject.toml): scikit-build-core puts the build
# environment's site-packages on CMAKE_PREFIX_PATH.
find_package(nanobind CONFIG)
if(NOT nanobind_FOUND)
  message(FATAL_ERROR
    "nanobind was not found: build wbc with pip (pip install .), which installs the build \
requirements of pyproject.toml, or install nanobind into this Python.")
endif()

# Pinocchio, Boost.Python and Eigen come from the cmeel wheels (pin and its dependencies,
# cmeel-eigen, cmeel-urdfdom-headers: the build requirements of pyproject.toml), installed under
# <site-packages>/cmeel.prefix. The prefix is the one of the `pin` that this Python imports, so
# that the module is built against the Pinocchio it will run with.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
          "import importlib.metadata as m; print(m.distribution('pin').locate_file('cmeel.prefix'))"
  OUTPUT_VARIABLE WBC_CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE
  RESULT_VARIABLE WBC_CMEEL_FOUND ERROR_QUIET)
if(NOT WBC_CMEEL_FOUND EQUAL 0 OR NOT EXISTS "${WBC_CMEEL_PREFIX}")
  message(FATAL_ERROR
    "The Python package pin (Pinocchio) was not found by ${Python_EXECUTABLE}: build wbc with \
pip (pip install .), which installs the build requirements of pyproject.toml.")
endif()
list(PREPEND CMAKE_PREFIX_PATH "${WBC_CMEEL_PREFIX}")
find_package(pinocchio CONFIG)
if(NOT pinocchio_FOUND)
  message(FATAL_ERROR
    "Pinocchio's CMake configuration was not found under ${WBC_CMEEL_PREFIX} (it needs the \
wheels cmeel-eigen and cmeel-urdfdom-headers beside pin): build wbc with pip (pip install .).")
endif()
# Boost.Python, which holds the converters of Pinocchio's Python types (the module takes the
# pinocchio.Model built in Python): the wheel's own library, found directly (Boost's CMake
# configuration rejects it as a debug-runtime variant when Pinocchio's configuration ran first).
set(WBC_BOOST_PYTHON_NAME boost_python${Python_VERSION_MAJOR}${Python_VERSION_MINOR})
find_library(WBC_BOOST_PYTHON NAMES ${WBC_BOOST_PYTHON_NAME}
             PATHS "${WBC_CMEEL_PREFIX}/lib" NO_DEFAULT_PATH)
if(NOT WBC_BOOST_PYTHON)
  message(FATAL_ERROR "lib${WBC_BOOST_PYTHON_NAME} of the pin wheel was not found in ${WBC_CMEEL_PREFIX}/lib.")
endif()

# ProxSuite's dense QP (header-only) for the hqp cascade and the weighted QP: the headers of the
# proxsuite wheel (a build requirement of pyproject.toml), in the same cmeel prefix.
find_path(WBC_PROXSUITE_INCLUDE proxsuite/proxqp/dense/dense.hpp
          PATHS "${WBC_CMEEL_PREFIX}/include" NO_DEFAULT_PATH)
if(NOT WBC_PROXSUITE_INCLUDE)
  message(FATAL_ERROR
    "ProxSuite's headers were not found under ${WBC_CMEEL_PREFIX}/include: build wbc with pip \
(pip install .), which installs the build requirements of pyproject.toml (proxsuite).")
endif()

# Every translation unit under src/ goes into the module (CONFIGURE_DEPENDS: a file added or
# removed there is seen by the next build).
file(GLOB WBC_CORE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
if(NOT WBC_CORE_SOURCES)
  message(FATAL_ERROR "No src/*.cpp found in ${CMAKE_CURRENT_SOURCE_DIR}: the sources of wbc._core are missing.")
endif()

# NOMINSIZE: nanobind otherwise compiles with -Os, which made Pinocchio's templates 3.6-6.4x
# slower. The optimisation level is the Release one (-O3), with no -march=native: the module
# runs on any machine of the architecture it was built on.
nanobind_add_module(_core NOMINSIZE ${WBC_CORE_SOURCES})
target_include_directories(_core PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src" "${WBC_PROXSUITE_INCLUDE}")
target_link_libraries(_core PRIVATE pinocchio::pinocchio_default "${WBC_BOOST_PYTHON}")
# Installed beside the pin wheel's libraries: wbc/ and cmeel.prefix/ are both in site-packages.
set_target_properties(_core PROPERTIES INSTALL_RPATH "$ORIGIN/../cmeel.prefix/lib")
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  # Same inputs, same bits as the Python reference: no fused multiply-add contraction, no
  # reassociation (no -ffast-math).
  target_compile_options(_core PRIVATE -ffp-contract=off -Wall -Wextra)
  # ProxSuite's iterations, one function template, take 19-21 s to compile at -O3 on an idle
  # machine and 30-31 s on a loaded one (-O2 the same), 15-19 s at -O1, with the same bits and
  # the same solve time (docs/performance.md, Build).
  set_source_files_properties(src/dense_qp_solve.cpp PROPERTIES COMPILE_OPTIONS "-O1")
endif()

install(TARGETS _core LIBRARY DESTINATION wbc)
