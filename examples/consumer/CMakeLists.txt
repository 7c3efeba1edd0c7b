# A separate project that links the installed libwrinkle, as a user's app would.
cmake_minimum_required(VERSION 3.25)
project(wrinkle_consumer LANGUAGES CXX)
find_package(wrinkle 0.1 CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE wrinkle::wrinkle)
