// The paper's figures (Figs. 5-13) from a reproduction: each figure's data as a table
// of named columns, and the acceptance checks its caption carries. Pure: no files.
//
//   fig5/6/7  gel/sponge/steel, paper input: t, f_h, x_m, x_s, fhat_m, fhat_s
//   fig8      online training residual S of gel and sponge: t, s_gel, s_sponge
//   fig9a     the same for steel: t, s_steel
//   fig10/11/9b  gel/sponge/steel stiffness against penetration p: the online k_nn on
//             identified contact samples (k_online, with that sample's k_true as
//             k_true_online), the memorized curve at ẋ = 0 (k_memorized) and the true
//             curve at ẋ = 0 (k_true), rows sorted by p; a cell a series lacks is NaN
//   fig12     the gel ramp run of the memorization: t, f_h, x_m, x_s, fhat_m, fhat_s
//   fig13     gel and sponge memorized into one network, the sponge shifted: x = p +
//             shift, k_true_gel, k_memorized_gel, k_true_sponge, k_memorized_sponge
// Units are SI (telemetry.h). Time series keep every `stride`-th sample so that a figure
// has at most kFigureMaxRows rows per series.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "haptics/report.h"

namespace haptics {

inline constexpr std::size_t kFigureMaxRows = 2000;

struct FigureTable {
  std::string id;                        //!< "fig5", ...
  std::vector<std::string> columns;      //!< the first is the x axis
  std::vector<std::vector<double>> data; //!< column-major: data[c][row]; NaN = no value
};

//! One acceptance check of a figure's caption: `value` (a field of the report, never
//! recomputed) against `limit` by `op` ("<=" or ">="). `basis` says where the limit
//! comes from. A non-finite value fails.
struct PaperCheck {
  std::string figure;  //!< "fig10"
  std::string key;     //!< stable name of the figure: "gel.smnn.k_err_p90"
  std::string label;   //!< for people
  std::string unit;    //!< "1" (a ratio), "s", "N", "m", "N/m"
  double value = 0;
  std::string op;      //!< "<=", ">=", or "" for a measured value shown without a check
  double limit = 0;
  bool pass = false;
  std::string basis;
};

//! Every figure's table, in the order above. `records` must come from the same
//! Reproduce call as `report`.
std::vector<FigureTable> PaperFigureTables(const ReproductionReport& report, const ReproductionRecords& records);

//! The checks of every figure, from the report's figures.
std::vector<PaperCheck> PaperChecks(const ReproductionReport& report);

nlohmann::json ToJson(const PaperCheck& check);
nlohmann::json ToJson(const FigureTable& table);
//! The CSV of one table: a header of column names, NaN as an empty cell, %.9g numbers.
std::string ToCsv(const FigureTable& table);

//! Everything a figure page needs: {"config", "duration", "epochs", "report" (the
//! `reproduce --json` object), "tables": {id: table}, "laws" (LawScoreboards of the
//! same config and duration: the scoreboard under both SMNN laws)}.
nlohmann::json PaperFiguresJson(const nlohmann::json& config, double duration, int epochs,
                                const ReproductionReport& report, const std::vector<FigureTable>& tables,
                                const nlohmann::json& laws);

}  // namespace haptics
