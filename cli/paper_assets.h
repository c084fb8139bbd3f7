// The browser code the offline report inlines, embedded at build time (cli/CMakeLists.txt):
// uPlot (node_modules/uplot/dist) and the figure definitions shared with the dashboard
// (web/paper_figures.js, web/paper.css). Empty when uPlot was not installed at configure time.
#pragma once

namespace hapticsim {

extern const char* const kUplotJs;
extern const char* const kUplotCss;
extern const char* const kPaperFiguresJs;
extern const char* const kPaperCss;

}  // namespace hapticsim
