// The recording as CSV: a header of kTelemetryFields, one row per record, numbers in
// shortest round-trip form (the download and the memorize input are the same text;
// the file streamed to disk, recording_file.h, holds the same rows as float64).
#pragma once

#include <string>
#include <vector>

#include "haptics/telemetry.h"

namespace haptics::server {

std::string RecordingCsv(const std::vector<TelemetryRecord>& rows);

}  // namespace haptics::server
