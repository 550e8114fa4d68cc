cmake_minimum_required(VERSION 3.22)
project(retarget VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(RETARGET_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RETARGET_TESTS "Build the tests" ON)
option(RETARGET_FUZZ "Link the fuzz targets with libFuzzer (clang; scripts/fuzz)" OFF)

# Every dependency comes from Debian's packages (scripts/common.sh lists them).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs video calib3d photo dnn)
find_package(Ceres 2 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(dlib REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET
  libavformat libavcodec libavutil libswscale libswresample libavdevice)

set(RETARGET_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wconversion
  -Wno-sign-conversion -Werror=return-type)
# CI builds with every warning an error (scripts/test), so that none comes back.
option(RETARGET_WERROR "treat the project's warnings as errors" OFF)
if(RETARGET_WERROR)
  list(APPEND RETARGET_WARNINGS -Werror)
endif()
if(RETARGET_SANITIZE)
  set(RETARGET_SAN_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined)
  add_compile_options(${RETARGET_SAN_FLAGS})
  add_link_options(${RETARGET_SAN_FLAGS})
endif()

if(RETARGET_FUZZ)
  # Coverage for libFuzzer in every library; the fuzz targets link the fuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# retarget_unsanitized(SOURCE...): in the sanitized build, these files of the current folder
# are compiled without the sanitizers. For the files that instantiate dlib's detector and
# predictor (header templates): under ASan and UBSan those ran 10-20 times slower than plain
# and took most of the sanitized tests' time, checking dlib rather than this project. Malloc
# and free stay intercepted everywhere.
function(retarget_unsanitized)
  if(RETARGET_SANITIZE)
    set_source_files_properties(${ARGN} PROPERTIES
      COMPILE_OPTIONS "-fno-sanitize=address,undefined" SKIP_UNITY_BUILD_INCLUSION ON
      SKIP_PRECOMPILE_HEADERS ON)
  endif()
endfunction()

# retarget_target(NAME): the project's compile settings on one target.
function(retarget_target name)
  target_compile_options(${name} PRIVATE ${RETARGET_WARNINGS})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
endfunction()

configure_file(app/version.h.in ${PROJECT_BINARY_DIR}/generated/app/version.h @ONLY)

# The layers, each using only those above it here (tests/app/layers_test.cc checks the
# includes): base, the pipeline, media I/O and the face domain, the stages (algorithms and
# their adapters), the application.
add_subdirectory(base)
add_subdirectory(pipeline)
add_subdirectory(media)
add_subdirectory(face)
add_subdirectory(stages)
add_subdirectory(app)

if(RETARGET_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
add_subdirectory(fuzz)

# `cpack -G DEB`: a Debian package of what `cmake --install` puts in place, depending on the
# Debian packages the executable links (dpkg-shlibdeps) and the data it reads.
set(CPACK_PACKAGE_NAME retarget)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "retarget developers <retarget@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
  "re-targets a reference video's head pose and expression onto a subject from a few photos")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_PACKAGE_SECTION video)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# dpkg-shlibdeps sees what is linked; OpenCV's image codecs are loaded when first used
# (media/image_io.h), and dlib's landmark model is read from libdlib-data.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libdlib-data, libopencv-imgcodecs406")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
include(CPack)
