#include "haptics/sweep.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <map>
#include <mutex>
#include <thread>

#include "haptics/check.h"
#include "haptics/json_reader.h"
#include "haptics/report.h"

namespace haptics {

using nlohmann::json;

namespace {

// The score's keys that are not a figure of the run (its label, the paper's value, the
// bands) or repeat one under another name (training_residual.* = convergence_s and
// force_rmse; k_smnn, k_rls = smnn.k_median, rls.k_median).
constexpr std::string_view kNotFigures[] = {"name", "paper_k", "bands", "training_residual", "k_smnn", "k_rls"};

void Flatten(const json& j, const std::string& prefix, json& out) {
  for (const auto& [key, value] : j.items()) {
    if (prefix.empty() && std::find(std::begin(kNotFigures), std::end(kNotFigures), key) != std::end(kNotFigures)) {
      continue;
    }
    const std::string name = prefix.empty() ? key : prefix + "." + key;
    if (value.is_object()) {
      Flatten(value, name, out);
    } else {
      out[name] = value;
    }
  }
}

json Figures(const RunScore& score, std::optional<double> diverged_at) {
  json out = json::object();
  Flatten(ToJson(score), "", out);
  out["diverged_at_s"] = diverged_at ? json(*diverged_at) : json();
  return out;
}

// A value's JSON text as the grid holds it (our own dump: trusted).
json ValueOf(const std::string& text) { return json::parse(text); }

std::string CsvCell(std::string text) {
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string out = "\"";
  for (const char c : text) {
    out += c;
    if (c == '"') out += '"';
  }
  return out + "\"";
}

std::string CsvValue(const json& v) {
  if (v.is_string()) return CsvCell(v.get<std::string>());
  if (v.is_number_float()) {
    const double d = v.get<double>();
    return std::isfinite(d) ? FormatNumber(d) : std::string();
  }
  if (v.is_null()) return {};
  return CsvCell(v.dump());
}

// FNV-1a, 64 bits, as 16 hex digits.
std::string Hash(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (const unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char out[17];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
  return out;
}

std::string Describe(const SweepAssignment& a) {
  std::string out;
  for (const auto& [path, value] : a) {
    if (!out.empty()) out += ", ";
    out.append(path).append("=").append(value);
  }
  return out;
}

bool ParseCount(std::string_view text, long long& out) {
  if (text.empty() || text.size() > 18) return false;
  out = 0;
  for (const char c : text) {
    if (c < '0' || c > '9') return false;
    out = out * 10 + (c - '0');
  }
  return true;
}

std::string MergeCsv(const std::vector<SweepPart>& parts) {
  std::string header;
  long long size = -1;
  std::string sweep_id;
  std::map<long long, std::string_view> lines;
  std::vector<std::pair<std::string, std::vector<long long>>> cover;
  for (const SweepPart& part : parts) {
    std::string_view text = part.text;
    if (text.empty() || text.back() != '\n') throw ParamError(part.name, "is not a complete sweep CSV (no final line break)");
    std::vector<long long> points;
    bool first = true;
    std::size_t line_no = 0;
    while (!text.empty()) {
      const std::size_t nl = text.find('\n');
      const std::string_view line = text.substr(0, nl);
      text.remove_prefix(nl + 1);
      ++line_no;
      if (first) {
        first = false;
        if (line.rfind("point,grid_size,sweep_id,", 0) != 0) throw ParamError(part.name, "is not a sweep CSV (header)");
        if (header.empty()) header = line;
        if (line != header) throw ParamError(part.name, "has another header than " + parts.front().name + ": another sweep");
        continue;
      }
      const std::string where = part.name + ":" + std::to_string(line_no);
      const std::size_t c1 = line.find(',');
      const std::size_t c2 = c1 == std::string_view::npos ? c1 : line.find(',', c1 + 1);
      const std::size_t c3 = c2 == std::string_view::npos ? c2 : line.find(',', c2 + 1);
      long long point = 0, grid_size = 0;
      if (c3 == std::string_view::npos || !ParseCount(line.substr(0, c1), point) ||
          !ParseCount(line.substr(c1 + 1, c2 - c1 - 1), grid_size)) {
        throw ParamError(where, "is not a sweep row (point,grid_size,sweep_id,…)");
      }
      const std::string_view id = line.substr(c2 + 1, c3 - c2 - 1);
      if (size < 0) {
        size = grid_size;
        sweep_id = id;
      }
      if (grid_size != size || id != sweep_id) throw ParamError(where, "is a row of another sweep (grid_size, sweep_id)");
      points.push_back(point);
      lines[point] = line;
    }
    cover.emplace_back(part.name, std::move(points));
  }
  if (size < 0) throw ParamError("sweep-merge", "no input holds a row: the grid's size is unknown");
  CheckShardCover(cover, size);
  std::string out = header + "\n";
  for (const auto& [point, line] : lines) (out += line) += '\n';
  return out;
}

std::string MergeJson(const std::vector<SweepPart>& parts) {
  json sweep;
  std::map<long long, json> rows;
  std::vector<std::pair<std::string, std::vector<long long>>> cover;
  for (const SweepPart& part : parts) {
    json doc = ParseJson(part.text, part.name);
    ObjectReader r(doc, "");
    r.Require("sweep", "is required (not a sweep output)");
    r.Require("rows", "is required (not a sweep output)");
    const json& description = r.Object("sweep");
    const json* list = r.Array("rows");
    r.Get("shard");
    r.RejectUnknown();
    if (sweep.is_null()) sweep = description;
    if (description != sweep) throw ParamError(part.name, "is a shard of another sweep than " + parts.front().name);
    std::vector<long long> points;
    for (std::size_t i = 0; i < list->size(); ++i) {
      const json& row = (*list)[i];
      long long point = -1;
      ObjectReader rr(row, AtIndex(part.name + ": rows", i));
      rr.Integer("point", point, 0LL, kMaxSweepPoints - 1);
      if (point < 0) throw ParamError(rr.At("point"), "is required");
      points.push_back(point);
      rows[point] = row;
    }
    cover.emplace_back(part.name, std::move(points));
  }
  long long size = 0;
  ObjectReader(sweep, "sweep").Integer("points", size, 1LL, kMaxSweepPoints);
  CheckShardCover(cover, size);
  json list = json::array();
  for (auto& [point, row] : rows) list.push_back(std::move(row));
  return json{{"sweep", sweep}, {"rows", std::move(list)}}.dump() + "\n";
}

}  // namespace

SweepAxis ParseGridAxis(std::string_view text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    throw ParamError("--grid " + std::string(text), "expected PATH=VALUES (a JSON list [a,b,...] or a range a..b)");
  }
  SweepAxis axis;
  axis.path = std::string(text.substr(0, eq));
  const std::string what = "--grid " + axis.path;
  const std::string_view values = text.substr(eq + 1);
  if (!values.empty() && values.front() == '[') {
    const json list = ParseJson(values, what);
    if (!list.is_array()) throw ParamError(what, "expected a JSON list");
    for (const json& v : list) {
      if (v.is_number() && !std::isfinite(v.get<double>())) throw ParamError(what, "holds a non-finite number");
      axis.values.push_back(v.dump());
    }
  } else if (values.find("..") != std::string_view::npos) {
    axis.values = IntegerRange(values, what);
  } else {
    throw ParamError(what, "\"" + std::string(values) + "\" is neither a JSON list [a,b,...] nor an integer range a..b");
  }
  if (axis.values.empty()) throw ParamError(what, "the list is empty");
  return axis;
}

json PointConfig(const SweepSpec& spec, long long point) {
  json j = spec.base;
  for (const auto& [path, value] : spec.grid.Assignment(point)) SetByPath(j, path, value);
  return j;
}

void ValidateSweep(const SweepSpec& spec) {
  CheckPositive("--duration", spec.duration, kMaxSweepDuration);
  for (long long p = 0; p < spec.grid.size(); ++p) {
    try {
      const ExperimentConfig config = LoadExperimentConfig(PointConfig(spec, p), spec.load);
      if (spec.duration < config.sample_time) {
        throw ParamError("--duration", FormatNumber(spec.duration) + " is shorter than one sample (" +
                                           FormatNumber(config.sample_time) + " s)");
      }
    } catch (const ParamError& e) {
      throw ParamError(e.path(), e.message() + " (at grid point " + std::to_string(p) + ": " +
                                     Describe(spec.grid.Assignment(p)) + ")");
    }
  }
}

json SweepDescription(const SweepSpec& spec) {
  json grid = json::array();
  for (const SweepAxis& axis : spec.grid.axes()) {
    json values = json::array();
    for (const std::string& v : axis.values) values.push_back(ValueOf(v));
    grid.push_back({{"path", axis.path}, {"values", std::move(values)}});
  }
  return {{"grid", std::move(grid)}, {"points", spec.grid.size()}, {"duration", spec.duration}, {"config", spec.base}};
}

const std::vector<std::string>& SweepFigureNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    const json figures = Figures(RunScore{}, std::nullopt);
    for (const auto& [name, value] : figures.items()) out.push_back(name);
    return out;
  }();
  return names;
}

SweepRow RunSweepPoint(const SweepSpec& spec, long long point, SweepBuffers& buffers) {
  const ExperimentConfig config = LoadExperimentConfig(PointConfig(spec, point), spec.load);
  RunScorer& scorer = buffers.scorer;
  scorer.Reset({}, static_cast<std::size_t>(std::llround(spec.duration / config.sample_time)));
  const RunSummary run = Run(config, spec.duration, [&scorer](const TelemetryRecord& r) { scorer.Add(r); });
  RunScore score = scorer.Finish({});
  score.nonfinite_events = run.nonfinite_events;
  std::optional<double> diverged_at;
  if (run.fault) diverged_at = static_cast<double>(run.records) * config.sample_time;
  return {point, Figures(score, diverged_at)};
}

SweepRow RunSweepPoint(const SweepSpec& spec, long long point) {
  SweepBuffers buffers;
  return RunSweepPoint(spec, point, buffers);
}

std::vector<SweepRow> RunSweep(const SweepSpec& spec, PointRange range, int threads, const SweepProgress& progress,
                               const std::atomic<bool>* cancel) {
  const long long total = range.size();
  const auto cancelled = [cancel] { return cancel && cancel->load(); };
  std::vector<std::optional<SweepRow>> slots(static_cast<std::size_t>(std::max(total, 0LL)));
  if (threads <= 1 || total <= 1) {
    SweepBuffers buffers;
    for (long long i = 0; i < total && !cancelled(); ++i) {
      slots[static_cast<std::size_t>(i)] = RunSweepPoint(spec, range.begin + i, buffers);
      if (progress) progress(i + 1, total);
    }
  } else {
    // Workers take the next point from a shared counter and put its row in its slot:
    // the order of the rows never depends on which finishes first.
    std::atomic<long long> next{0}, done{0};
    std::atomic<bool> failed{false};
    std::exception_ptr error;
    std::mutex mu;
    std::condition_variable wake;
    const auto work = [&] {
      SweepBuffers buffers;  // this thread's, from point to point
      for (long long i; !failed && !cancelled() && (i = next++) < total;) {
        try {
          slots[static_cast<std::size_t>(i)] = RunSweepPoint(spec, range.begin + i, buffers);
        } catch (...) {
          std::lock_guard lock(mu);
          if (!error) error = std::current_exception();
          failed = true;
        }
        ++done;
        wake.notify_one();
      }
    };
    std::vector<std::thread> pool;
    const int n = static_cast<int>(std::min<long long>(threads, total));
    for (int t = 0; t < n; ++t) pool.emplace_back(work);
    {
      std::unique_lock lock(mu);
      while (done < total && !failed && !cancelled()) {
        wake.wait_for(lock, std::chrono::milliseconds(100));
        if (progress) {
          lock.unlock();
          progress(done, total);
          lock.lock();
        }
      }
    }
    for (std::thread& t : pool) t.join();
    if (error) std::rethrow_exception(error);
    if (progress) progress(done, total);
  }
  std::vector<SweepRow> rows;
  for (auto& slot : slots) {
    if (slot) rows.push_back(std::move(*slot));
  }
  return rows;
}

std::string SweepCsv(const SweepSpec& spec, const std::vector<SweepRow>& rows) {
  std::string out = "point,grid_size,sweep_id";
  for (const SweepAxis& axis : spec.grid.axes()) out += "," + CsvCell(axis.path);
  for (const std::string& name : SweepFigureNames()) out += "," + name;
  out += "\n";
  const std::string prefix = "," + std::to_string(spec.grid.size()) + "," + Hash(SweepDescription(spec).dump());
  for (const SweepRow& row : rows) {
    out += std::to_string(row.point) + prefix;
    for (const auto& [path, value] : spec.grid.Assignment(row.point)) out.append(",").append(CsvValue(ValueOf(value)));
    for (const std::string& name : SweepFigureNames()) out.append(",").append(CsvValue(row.figures.at(name)));
    out += "\n";
  }
  return out;
}

json SweepJson(const SweepSpec& spec, const std::vector<SweepRow>& rows, std::optional<Shard> shard) {
  json list = json::array();
  for (const SweepRow& row : rows) {
    json params = json::object();
    for (const auto& [path, value] : spec.grid.Assignment(row.point)) params[path] = ValueOf(value);
    list.push_back({{"point", row.point}, {"params", std::move(params)}, {"figures", row.figures}});
  }
  json out = {{"sweep", SweepDescription(spec)}, {"rows", std::move(list)}};
  if (shard) out["shard"] = {{"index", shard->index}, {"count", shard->count}};
  return out;
}

std::string MergeSweepOutputs(const std::vector<SweepPart>& parts) {
  if (parts.empty()) throw ParamError("sweep-merge", "needs at least one input");
  const auto is_json = [](const SweepPart& p) {
    const std::size_t first = p.text.find_first_not_of(" \t\r\n");
    return first != std::string::npos && p.text[first] == '{';
  };
  for (const SweepPart& p : parts) {
    if (is_json(p) != is_json(parts.front())) {
      throw ParamError(p.name, "is not in the format of " + parts.front().name + " (all CSV or all JSON)");
    }
  }
  return is_json(parts.front()) ? MergeJson(parts) : MergeCsv(parts);
}

}  // namespace haptics
