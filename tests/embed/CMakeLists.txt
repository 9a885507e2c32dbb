# A host program that embeds the real-time core, built against the *installed* package only:
#   cmake -S tests/embed -B /tmp/embed -DCMAKE_PREFIX_PATH=<install prefix> && cmake --build /tmp/embed
# It is not part of the rins build; tests/embed/run_embed.sh configures, builds and runs it.
cmake_minimum_required(VERSION 3.20)
project(rins_embed_host LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(rins 0.2 REQUIRED)

add_executable(embed_host embed_host.cpp)
target_link_libraries(embed_host PRIVATE rins::filter)
