# An out-of-tree myoflow feature plug-in, built against an installed myoflow.
cmake_minimum_required(VERSION 3.16)
project(myoflow_feature_mav_ratio C)
find_package(myoflow 0.1 REQUIRED)
add_library(myoflow_feature_mav_ratio MODULE mav_ratio.c)
target_link_libraries(myoflow_feature_mav_ratio PRIVATE myoflow::plugin m)
target_compile_options(myoflow_feature_mav_ratio PRIVATE -Wall -Wextra -Werror)
