#include "recording_csv.h"

namespace haptics::server {

std::string RecordingCsv(const std::vector<TelemetryRecord>& rows) {
  std::string text = CsvHeader();
  text.reserve(text.size() + rows.size() * 24 * kTelemetryFields.size());
  for (const auto& row : rows) AppendCsvRow(text, row);
  return text;
}

}  // namespace haptics::server
