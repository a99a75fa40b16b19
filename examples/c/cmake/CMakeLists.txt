# The C host example built with plain CMake against the installed comanip package:
#   cargo xtask capi-package
#   cmake -S examples/c/cmake -B build -DCMAKE_PREFIX_PATH=$PWD/target/capi/package/host
#   cmake --build build && ./build/comanip_host > host.csv
# (`cargo xtask test capi` does exactly this and compares the output with the gcc build.)
cmake_minimum_required(VERSION 3.13)
project(comanip_host_example C)
find_package(comanip 0.1 CONFIG REQUIRED)
add_executable(comanip_host ../host.c)
set_target_properties(comanip_host PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON)
target_link_libraries(comanip_host PRIVATE comanip::comanip)
