# myoflow::plot — the figures bench and eval write: stand-alone SVG, written by hand (one palette,
# axes, legends and units on every figure): latency CDFs, bars on a log time axis, lines, signed
# columns, confusion matrices.
add_library(myoflow_plot src/cdf.cpp src/bars.cpp src/lines.cpp src/columns.cpp src/confusion.cpp src/svg.cpp)
add_library(myoflow::plot ALIAS myoflow_plot)
myoflow_export(myoflow_plot plot)
target_link_libraries(myoflow_plot PRIVATE fmt::fmt)
myoflow_warnings(myoflow_plot)
