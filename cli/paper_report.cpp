#include "paper_report.h"

#include <cstring>
#include <filesystem>
#include <fstream>

#include "haptics/check.h"
#include "paper_assets.h"

namespace hapticsim {
namespace {

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw haptics::ParamError(path.string(), "cannot write file");
  out << text;
  out.flush();
  if (!out) throw haptics::ParamError(path.string(), "write failed");
}

// JSON inside <script type="application/json">: "</" would end the element.
std::string ScriptSafe(std::string json) {
  for (std::size_t at = json.find("</"); at != std::string::npos; at = json.find("</", at + 3)) json.replace(at, 2, "<\\/");
  return json;
}

}  // namespace

std::string PaperReportHtml(const nlohmann::json& figures) {
  if (std::strlen(kUplotJs) == 0) {
    throw haptics::ParamError("--figures", "this hapticsim was built without uPlot (run scripts/install-deps.sh, then cmake again)");
  }
  std::string html =
      "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
      "<title>Haptic impedance lab: the paper's figures</title>\n<link rel=\"icon\" href=\"data:,\">\n<style>\n";
  html += kUplotCss;
  html += "\n</style>\n<style>\n";
  html += kPaperCss;
  html +=
      "\n</style>\n</head>\n<body class=\"paper\">\n<header><h1>The paper's figures, reproduced</h1>"
      "<span>written by hapticsim reproduce --figures; opens offline</span></header>\n"
      "<main id=\"paper-root\" aria-live=\"polite\"></main>\n<script>\n";
  html += kUplotJs;
  html += "\n</script>\n<script>\n";
  html += kPaperFiguresJs;
  html += "\n</script>\n<script id=\"paper-data\" type=\"application/json\">";
  html += ScriptSafe(figures.dump());
  html +=
      "</script>\n<script>\n"
      "const result = JSON.parse(document.getElementById('paper-data').textContent);\n"
      "window.__paper = PaperFigures.render(document.getElementById('paper-root'), result, uPlot);\n"
      "window.__paper.result = result;\nwindow.__paper.ready = true;\n</script>\n</body>\n</html>\n";
  return html;
}

void WritePaperFigures(const std::string& dir, const nlohmann::json& figures,
                       const std::vector<haptics::FigureTable>& tables) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw haptics::ParamError("--figures " + dir, "cannot create the directory");
  const std::string html = PaperReportHtml(figures);  // before any file: a build without uPlot writes nothing
  for (const haptics::FigureTable& t : tables) WriteText(fs::path(dir) / (t.id + ".csv"), haptics::ToCsv(t));
  WriteText(fs::path(dir) / "figures.json", figures.dump() + "\n");
  WriteText(fs::path(dir) / "report.html", html);
}

}  // namespace hapticsim
