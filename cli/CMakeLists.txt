# The offline report inlines uPlot and the shared figure code: read here at configure
# time (re-read when they change) into a generated source. Without node_modules (no
# npm ci yet) hapticsim builds, and `reproduce --figures` says what is missing.
set(HAPTICS_UPLOT_DIST ${PROJECT_SOURCE_DIR}/node_modules/uplot/dist)
set(HAPTICS_UPLOT_JS "")
set(HAPTICS_UPLOT_CSS "")
if(EXISTS ${HAPTICS_UPLOT_DIST}/uPlot.iife.min.js AND EXISTS ${HAPTICS_UPLOT_DIST}/uPlot.min.css)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
               ${HAPTICS_UPLOT_DIST}/uPlot.iife.min.js ${HAPTICS_UPLOT_DIST}/uPlot.min.css)
  file(READ ${HAPTICS_UPLOT_DIST}/uPlot.iife.min.js HAPTICS_UPLOT_JS)
  file(READ ${HAPTICS_UPLOT_DIST}/uPlot.min.css HAPTICS_UPLOT_CSS)
else()
  message(WARNING "node_modules/uplot is missing (run scripts/install-deps.sh): hapticsim reproduce --figures cannot write its HTML report")
endif()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${PROJECT_SOURCE_DIR}/web/paper_figures.js ${PROJECT_SOURCE_DIR}/web/paper.css)
file(READ ${PROJECT_SOURCE_DIR}/web/paper_figures.js HAPTICS_PAPER_FIGURES_JS)
file(READ ${PROJECT_SOURCE_DIR}/web/paper.css HAPTICS_PAPER_CSS)
configure_file(paper_assets.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/paper_assets.cpp @ONLY)

add_library(hapticsim_cli OBJECT hapticsim.cpp args.cpp sweep.cpp paper_report.cpp ${CMAKE_CURRENT_BINARY_DIR}/paper_assets.cpp)
target_include_directories(hapticsim_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hapticsim_cli PUBLIC haptics_core haptics_mcap)
target_compile_options(hapticsim_cli PRIVATE ${HAPTICS_WARNINGS})
add_executable(hapticsim)
target_link_libraries(hapticsim PRIVATE hapticsim_cli)
haptics_link_optimized(hapticsim)
# The same program linked without link-time optimization, for CTest lto_bit_identical.
if(HAPTICS_LTO_ACTIVE)
  add_executable(hapticsim-no-lto)
  target_link_libraries(hapticsim-no-lto PRIVATE hapticsim_cli)
endif()
