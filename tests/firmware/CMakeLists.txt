# Native (host) build of the portable firmware modules and their GoogleTest suites.
# Every firmware/lib/<module>/*.cpp goes into one library; every tests/firmware/test_<x>/
# directory becomes one test executable (plus the shared fakes in tests/firmware/support/ and
# the one main() in gtest_main.cpp). `pio test -e native` builds the same suites from the same
# files: PlatformIO compiles each test_<x>/ with the files at the top of this directory
# (gtest_main.cpp) and finds the support/ helpers and firmware/lib modules by their headers.
cmake_minimum_required(VERSION 3.16)
project(beaconnav_firmware_native CXX C)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
get_filename_component(REPO_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)

set(STRICT_FLAGS -Wall -Wextra -Werror -Wshadow -Wconversion -Wno-sign-conversion)
set(SANITIZE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)

find_package(GTest REQUIRED)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

file(GLOB FIRMWARE_LIB_SOURCES CONFIGURE_DEPENDS
     "${REPO_ROOT}/firmware/lib/*/*.cpp" "${REPO_ROOT}/firmware/lib/*/*.c")
file(GLOB FIRMWARE_LIB_DIRS LIST_DIRECTORIES true "${REPO_ROOT}/firmware/lib/*")
add_library(bn_firmware STATIC ${FIRMWARE_LIB_SOURCES})
foreach(dir ${FIRMWARE_LIB_DIRS})
  if(IS_DIRECTORY ${dir})
    target_include_directories(bn_firmware PUBLIC ${dir})
  endif()
endforeach()
target_include_directories(bn_firmware PUBLIC "${REPO_ROOT}/firmware/lib" "${REPO_ROOT}/hardware")
target_compile_options(bn_firmware PRIVATE ${STRICT_FLAGS} ${SANITIZE})
target_compile_definitions(bn_firmware PUBLIC BN_NATIVE=1)
target_link_options(bn_firmware PUBLIC ${SANITIZE})

file(GLOB SUPPORT_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp")
# The files PlatformIO compiles into every suite (the top of test_dir): the shared main().
file(GLOB TOP_LEVEL_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")

enable_testing()
include(GoogleTest)
file(GLOB TEST_DIRS LIST_DIRECTORIES true "${CMAKE_CURRENT_SOURCE_DIR}/test_*")
foreach(test_dir ${TEST_DIRS})
  if(IS_DIRECTORY ${test_dir})
    get_filename_component(test_name ${test_dir} NAME)
    file(GLOB test_sources CONFIGURE_DEPENDS "${test_dir}/*.cpp")
    if(test_sources)
      add_executable(${test_name} ${test_sources} ${TOP_LEVEL_SOURCES} ${SUPPORT_SOURCES})
      target_include_directories(${test_name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/support")
      target_compile_options(${test_name} PRIVATE ${STRICT_FLAGS} ${SANITIZE})
      target_compile_definitions(${test_name} PRIVATE
          BN_REPO_ROOT="${REPO_ROOT}")
      target_link_libraries(${test_name} PRIVATE bn_firmware GTest::gtest
          nlohmann_json::nlohmann_json Threads::Threads)
      gtest_discover_tests(${test_name} DISCOVERY_TIMEOUT 30)
    endif()
  endif()
endforeach()
