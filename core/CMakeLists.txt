# The libraries compile a few files per unit (unity builds): they share Eigen's and OpenCV's
# template instantiations, a fifth of the separate compiles' time (docs/benchmarks.md "CI").
# File-local names must differ across a library's files.
set(CMAKE_UNITY_BUILD ON)
set(CMAKE_UNITY_BUILD_BATCH_SIZE 6)

add_subdirectory(protocol)
add_subdirectory(sim)
add_subdirectory(plot)
add_subdirectory(imu)
add_subdirectory(vision)
add_subdirectory(force)
add_subdirectory(fusion)
add_subdirectory(tracker)
