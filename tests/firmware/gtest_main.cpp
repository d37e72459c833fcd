// The one main() of every native test program, for both runners of tests/firmware/test_*/:
// CMake (`make native-tests`: tests/firmware/CMakeLists.txt links this file into each suite
// instead of GoogleTest's gtest_main) and PlatformIO (`pio test -e native`: its GoogleTest
// runner needs the project to supply main(), and it compiles the files at the top of test_dir
// into every test suite). Returning RUN_ALL_TESTS()'s result lets CTest see a failure in the exit
// code; PlatformIO reads the results from the printed report and also fails on a non-zero exit.
#include <gtest/gtest.h>

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
