// `hapticsim reproduce --figures DIR`: the paper's figures as files. One CSV per figure
// (fig5.csv … fig13.csv, paper_figures.h), figures.json (the data the pages draw) and
// report.html: one self-contained page (uPlot, the shared figure definitions and the
// data inlined) that opens from file:// with no network.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "haptics/paper_figures.h"

namespace hapticsim {

//! The report page for `figures` (haptics::PaperFiguresJson). Throws when this build
//! has no uPlot to inline.
std::string PaperReportHtml(const nlohmann::json& figures);

//! Writes the CSVs, figures.json and report.html into `dir` (created if missing).
//! Throws haptics::ParamError naming the file that cannot be written.
void WritePaperFigures(const std::string& dir, const nlohmann::json& figures,
                       const std::vector<haptics::FigureTable>& tables);

}  // namespace hapticsim
