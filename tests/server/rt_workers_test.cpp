// The real-time workers, placement and the live-input path, without sockets: counts,
// order and bit-identity only (timings belong to the load benchmark).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <numeric>
#include <thread>

#include "experiments.h"
#include "foxglove_hub.h"
#include "haptics/config.h"
#include "publisher.h"
#include "recording_csv.h"
#include "recording_file.h"
#include "rt_loop.h"

namespace haptics::server {
namespace {

using nlohmann::json;

void SleepMs(int ms) { std::this_thread::sleep_for(std::chrono::milliseconds(ms)); }

RtOptions Options(int workers) {
  RtOptions o;
  o.workers = workers;
  o.lock_memory = false;
  o.sched_fifo = true;  // granted to root or with an rtprio limit; the loop carries on without
  return o;
}

std::unique_ptr<Slot> MakeSlot(const json& config, std::size_t ring = 64) {
  return std::make_unique<Slot>(std::make_unique<Experiment>(LoadExperimentConfig(config)), ring);
}

void Add(RtLoop& rt, Slot& s, int worker) {
  s.worker = worker;
  ASSERT_TRUE(rt.PushFromNonRT(Command{.type = Command::Type::kAdd, .slot = &s}));
  ASSERT_TRUE(rt.PushFromNonRT(Command{.type = Command::Type::kStart, .slot = &s}));
}

// Runs the control side's duty (completing moves, taking back what the loop returns).
void Drain(RtLoop& rt) {
  Command c;
  while (rt.PopReturnedFromNonRT(c)) {
  }
}

// ---- Placement: synthetic costs, no threads.

TEST(Placement, LeastLoadedWorkerBalancesSyntheticCosts) {
  // Costs of 40 experiments [s/s], uneven on purpose (a few expensive ones late).
  std::vector<double> costs;
  for (int i = 0; i < 40; ++i) costs.push_back(0.002 + 0.001 * ((i * 7) % 11) + (i % 13 == 12 ? 0.03 : 0.0));
  for (const std::size_t workers : {1u, 2u, 3u, 8u}) {
    std::vector<WorkerLoad> loads(workers);
    for (const double c : costs) {
      const std::size_t w = ChooseWorker(loads, c, -1, 0);
      for (const auto& l : loads) ASSERT_LE(loads[w].need, l.need);  // the least loaded
      loads[w].need += c;
      loads[w].experiments += 1;
    }
    double lo = 1e9, hi = 0, total = 0;
    for (const auto& l : loads) lo = std::min(lo, l.need), hi = std::max(hi, l.need), total += l.need;
    const double biggest = *std::max_element(costs.begin(), costs.end());
    EXPECT_LE(hi - lo, biggest + 1e-12) << workers << " workers";  // greedy list scheduling bound
    EXPECT_NEAR(total, std::accumulate(costs.begin(), costs.end(), 0.0), 1e-12);
  }
  // Ties go to the worker with fewer experiments (paused ones count), then the lower index.
  EXPECT_EQ(ChooseWorker({{0.1, 3}, {0.1, 1}, {0.1, 1}}, 0.01, -1, 0), 1u);
}

TEST(Placement, APlacedExperimentMovesOnlyWhenItPays) {
  // Stays: the gap to the least-loaded worker is within its own need.
  EXPECT_EQ(ChooseWorker({{0.20, 5}, {0.15, 5}}, 0.10, 0, 0.5), 0u);
  // Moves: the gap exceeds its need.
  EXPECT_EQ(ChooseWorker({{0.30, 5}, {0.15, 5}}, 0.10, 0, 0.5), 1u);
  // Moves: it no longer fits beside the others where it is.
  EXPECT_EQ(ChooseWorker({{0.45, 5}, {0.40, 5}}, 0.10, 0, 0.5), 1u);
  // A move never ping-pongs: placed again from the new worker, it stays.
  EXPECT_EQ(ChooseWorker({{0.30, 5}, {0.15, 5}}, 0.10, 1, 0.5), 1u);
  // Rebalancing after a delete: the one nearest half the gap; none if none narrows it.
  EXPECT_EQ(RebalanceCandidate({0.05, 0.09, 0.2}, 0.2), 1);
  EXPECT_EQ(RebalanceCandidate({0.3, 0.4}, 0.2), -1);
  EXPECT_EQ(RebalanceCandidate({}, 0.2), -1);
}

TEST(Placement, RegistryPlacesByMeasuredCost) {
  ServerConfig config;
  config.realtime.max_load = 0.5;
  RtLoop rt(Options(2));
  Experiments reg(config, rt);
  // Three cheap ones and one about ten times their cost (sub-steps): the expensive one
  // must end up alone beside the cheap ones, whatever the order of creation.
  json heavy = DefaultConfigJson();
  heavy["plant"]["substeps"] = heavy["plant"].value("substeps", 1) * 10;
  reg.Create(CreateRequest{.id = "a"});
  reg.Create(CreateRequest{.id = "heavy", .config = heavy});
  reg.Create(CreateRequest{.id = "b"});
  reg.Create(CreateRequest{.id = "c"});
  const auto worker = [&](const std::string& id) { return reg.View(id)["worker"].get<int>(); };
  EXPECT_NE(worker("heavy"), worker("b"));
  EXPECT_NE(worker("heavy"), worker("c"));
}

// ---- The loop: adding and moving never stall the others; a stall of 8 ms is caught up.

// A host stall beyond the catch-up bound during an attempt (server/README.md) repeats it,
// up to three times; a loop that adding or moving held would skip in every attempt.
TEST(RtWorkers, AddingAndMovingExperimentsNeverStallTheOthers) {
  bool clean = false;
  for (int attempt = 1; attempt <= 3 && !clean; ++attempt) {
    ServerConfig config;
    config.realtime.ring_records = 64;
    config.limits.max_experiments = 64;
    RtLoop rt(Options(2));
    Experiments reg(config, rt);
    rt.Start();
    std::vector<std::string> first;
    for (int i = 0; i < 4; ++i) first.push_back(reg.Create(CreateRequest{.id = "run-" + std::to_string(i)})["id"]);
    for (int i = 0; i < 30; ++i) SleepMs(10), reg.DrainReturned();
    const auto skipped = [&](const std::string& id) { return reg.View(id)["stats"]["skipped_steps"].get<long long>(); };
    const auto steps = [&](const std::string& id) { return reg.View(id)["stats"]["steps"].get<long long>(); };
    std::vector<long long> skipped0, steps0;
    for (const auto& id : first) skipped0.push_back(skipped(id)), steps0.push_back(steps(id));
    // 40 more (each built and probed off the loop), pauses and starts that re-place
    // them, deletes that rebalance, while the first four run.
    for (int i = 0; i < 40; ++i) {
      const std::string id = "new-" + std::to_string(i);
      reg.Create(CreateRequest{.id = id});
      if (i % 3 == 0) reg.Control(id, Command::Type::kPause);
      if (i % 5 == 0) reg.Remove(id);
      reg.DrainReturned();
    }
    int moved = 0;
    for (int round = 0; round < 20; ++round) {  // explicit moves of the first four, back and forth
      for (const auto& id : first) {
        const auto e = reg.SnapshotAll();
        for (const auto& s : e) {
          if (s.entry->id != id) continue;
          rt.MoveFromNonRT(s.entry->slot.get(), 1 - s.entry->slot->worker.load());
          ++moved;
        }
      }
      for (int k = 0; k < 3; ++k) SleepMs(5), reg.DrainReturned();
    }
    for (int i = 0; i < 30; ++i) SleepMs(10), reg.DrainReturned();
    long long skipped_during = 0;
    for (std::size_t i = 0; i < first.size(); ++i) {
      skipped_during += skipped(first[i]) - skipped0[i];
      EXPECT_GT(steps(first[i]), steps0[i]) << first[i];
    }
    EXPECT_EQ(moved, 80);
    long long loop_overruns = 0;
    std::int64_t worst_lag = 0;
    for (std::size_t w = 0; w < rt.worker_count(); ++w) {
      loop_overruns += rt.worker(w).stats().overruns.load();
      worst_lag = std::max(worst_lag, rt.worker(w).stats().max_lag_ns.load());
    }
    clean = skipped_during == 0 && loop_overruns == 0;
    std::printf("attempt %d: steps skipped by the first four %lld, loop overruns %lld, worst lag %.1f ms\n", attempt,
                skipped_during, loop_overruns, static_cast<double>(worst_lag) * 1e-6);
    rt.Stop();
    reg.DrainReturned();
  }
  EXPECT_TRUE(clean) << "the first four skipped steps in each of three attempts";
}

// A host can stall the process by itself too (on a virtual machine, a halted vCPU woken
// tens of milliseconds late; server/README.md). Such a stall during the 8 ms ones would
// push the lag past the bound: the attempt is then repeated, up to three times, and each
// attempt's lag is printed. A loop that did not catch 8 ms up would skip in every attempt.
TEST(RtWorkers, AStallOf8MsIsCaughtUpWithoutSkippingALongerOneIsCounted) {
  bool caught_up = false;
  for (int attempt = 1; attempt <= 3 && !caught_up; ++attempt) {
    RtLoop rt(Options(1));
    std::vector<std::unique_ptr<Slot>> slots;
    for (int i = 0; i < 3; ++i) slots.push_back(MakeSlot(DefaultConfigJson()));
    rt.Start();
    for (auto& s : slots) Add(rt, *s, 0);
    SleepMs(200);
    long long before = 0;
    for (auto& s : slots) before += s->stats.skipped_steps.load() + s->stats.overruns.load();
    const long long steps0 = slots[0]->stats.steps.load();
    for (int k = 0; k < 3; ++k) {  // three host stalls of 8 ms
      ASSERT_TRUE(rt.PushFromNonRT(Command{.type = Command::Type::kInjectStall, .slot = slots[0].get(), .value = 0.008}));
      SleepMs(100);
    }
    long long after = 0;
    for (auto& s : slots) after += s->stats.skipped_steps.load() + s->stats.overruns.load();
    EXPECT_GT(slots[0]->stats.steps.load(), steps0);
    caught_up = before == 0 && after == 0;
    std::printf("attempt %d: skipped steps and overruns before the 8 ms stalls %lld, after %lld; worst lag %.1f ms\n",
                attempt, before, after, static_cast<double>(rt.worker(0).stats().max_lag_ns.load()) * 1e-6);
    if (!caught_up) continue;
    // 60 ms is beyond the catch-up bound (20 ticks): the excess is skipped and counted.
    ASSERT_TRUE(rt.PushFromNonRT(Command{.type = Command::Type::kInjectStall, .slot = slots[0].get(), .value = 0.060}));
    SleepMs(150);
    for (auto& s : slots) {
      EXPECT_GT(s->stats.skipped_steps.load(), 0);
      EXPECT_GT(s->stats.overruns.load(), 0);
    }
    EXPECT_GT(rt.worker(0).stats().overruns.load(), 0);
    rt.Stop();
  }
  EXPECT_TRUE(caught_up) << "three stalls of 8 ms skipped steps in each of three attempts";
}

// ---- Determinism: the same records whichever worker steps an experiment, moved or not.

std::vector<TelemetryValues> RunRecords(int workers, bool move, const std::vector<json>& configs, long long n) {
  RtLoop rt(Options(workers));
  std::vector<std::unique_ptr<Slot>> slots;
  for (const auto& c : configs) slots.push_back(MakeSlot(c, 1 << 15));
  rt.Start();
  for (std::size_t i = 0; i < slots.size(); ++i) Add(rt, *slots[i], static_cast<int>(i) % workers);
  const auto done = [&] {
    return std::all_of(slots.begin(), slots.end(), [&](const auto& s) { return s->stats.steps.load() >= n; });
  };
  for (int k = 0; k < 2000 && !done(); ++k) {
    SleepMs(2);
    if (move && k % 5 == 0) {
      for (auto& s : slots) rt.MoveFromNonRT(s.get(), (s->worker.load() + 1) % workers);
    }
    Drain(rt);
  }
  for (auto& s : slots) rt.PushFromNonRT(Command{.type = Command::Type::kPause, .slot = s.get()});
  SleepMs(20);
  Drain(rt);
  rt.Stop();
  std::vector<TelemetryValues> out;
  for (auto& s : slots) {
    RtRecord r;
    long long k = 0;
    while (s->ring.pop(r) && k++ < n) out.push_back(ToValues(r.r));
    EXPECT_EQ(s->stats.ring_drops.load(), 0);
    EXPECT_GE(k, n);
  }
  return out;
}

TEST(RtWorkers, RecordsAreBitIdenticalWhicheverWorkerRunsThem) {
  json steel = DefaultConfigJson(), gentle = DefaultConfigJson();
  steel["environment"]["name"] = "steel";
  gentle["operator"]["profile"]["amplitude"] = 3.0;
  gentle["seed"] = 7;
  const std::vector<json> configs = {DefaultConfigJson(), steel, gentle, DefaultConfigJson()};
  const long long n = 3000;
  const auto single = RunRecords(1, false, configs, n);
  const auto spread = RunRecords(2, true, configs, n);
  ASSERT_EQ(single.size(), configs.size() * n);
  ASSERT_EQ(spread.size(), single.size());
  // Independent reference: the core stepped directly.
  std::vector<TelemetryValues> direct;
  for (const auto& c : configs) {
    Experiment e(LoadExperimentConfig(c));
    for (long long k = 0; k < n; ++k) direct.push_back(ToValues(e.Step()));
  }
  EXPECT_EQ(std::memcmp(single.data(), direct.data(), direct.size() * sizeof(TelemetryValues)), 0);
  EXPECT_EQ(std::memcmp(spread.data(), direct.data(), direct.size() * sizeof(TelemetryValues)), 0);
}

// ---- Live input: the next frame a client gets shows it, and it may come early.

struct Capture {
  std::mutex mu;
  std::vector<json> telemetry;
};

struct LiveRig {
  ServerConfig config;
  RtLoop rt{Options(2)};
  Experiments reg{config, rt};
  FoxgloveHub hub;
  Publisher pub{reg, config, hub};
  std::shared_ptr<Subscriber> sub = std::make_shared<Subscriber>();
  Capture cap;

  explicit LiveRig(double frame_hz) {
    json live = DefaultConfigJson();
    live["operator"]["profile"] = {{"type", "live"}};
    live["operator"]["hand"]["damping"] = 0;
    reg.Create(CreateRequest{.id = "live", .config = live});
    sub->frame_hz = frame_hz;
    sub->send = [this](std::shared_ptr<const std::string> f, bool telemetry, int) {
      sub->transit_frames -= 1;
      sub->transit_bytes -= static_cast<std::int64_t>(f->size());
      if (!telemetry) return;
      std::lock_guard lock(cap.mu);
      cap.telemetry.push_back(json::parse(*f));
    };
    reg.Subscribe("live", sub);
    rt.Start();
  }
  ~LiveRig() {
    rt.Stop();
    reg.DrainReturned();
  }
  std::size_t Frames() {
    std::lock_guard lock(cap.mu);
    return cap.telemetry.size();
  }
  // The f_h of a frame's newest row.
  double NewestFh(std::size_t i) {
    std::lock_guard lock(cap.mu);
    const json& f = cap.telemetry[i];
    const auto& fields = f["fields"];
    const auto k = static_cast<std::size_t>(std::find(fields.begin(), fields.end(), "f_h") - fields.begin());
    return f["rows"].back()[k].get<double>();
  }
  void PublishFor(int passes) {
    for (int i = 0; i < passes; ++i) pub.PublishOnce(MonotonicNs()), SleepMs(1);
  }
};

TEST(LiveInput, TheNextFrameShowsItEvenWhenFramesAreDueEveryPass) {
  LiveRig rig(1000);  // a frame is due at every pass
  rig.PublishFor(50);
  ASSERT_GT(rig.Frames(), 5u);
  for (int k = 1; k <= 5; ++k) {
    const double value = 2.0 + 0.25 * k;
    const std::size_t before = rig.Frames();
    ASSERT_TRUE(rig.reg.SetLiveForce("live", value));
    for (int i = 0; i < 3000 && rig.Frames() == before; ++i) rig.PublishFor(1);
    ASSERT_GT(rig.Frames(), before);
    EXPECT_EQ(rig.NewestFh(before), value) << "the first frame after the input";
    rig.PublishFor(10);
    for (std::size_t i = before; i < rig.Frames(); ++i) EXPECT_EQ(rig.NewestFh(i), value);
  }
}

TEST(LiveInput, AFrameThatShowsItGoesOutEarly) {
  LiveRig rig(0.1);  // a regular frame only every 10 s, and no frame fills up before
  rig.sub->frame_rows = 100000;
  rig.sub->next_frame_ns = MonotonicNs() + 10'000'000'000;
  rig.PublishFor(30);
  ASSERT_EQ(rig.Frames(), 0u);
  ASSERT_TRUE(rig.reg.SetLiveForce("live", 7.5));
  for (int i = 0; i < 3000 && rig.Frames() == 0; ++i) rig.PublishFor(1);  // at most ~3 s < 10 s
  ASSERT_EQ(rig.Frames(), 1u);
  EXPECT_EQ(rig.NewestFh(0), 7.5);
}

TEST(LiveInput, TimingRule) {
  const LiveInput none{0, 0, 0}, sent{1, 0, 0}, applied{1, 1, 500};
  EXPECT_EQ(LiveInputTiming(none, 0, true, 1000), LiveTiming::kAsDue);
  EXPECT_EQ(LiveInputTiming(sent, 0, true, 1000), LiveTiming::kHold);     // not applied yet
  EXPECT_EQ(LiveInputTiming(applied, 0, true, 400), LiveTiming::kHold);   // rows older than it
  EXPECT_EQ(LiveInputTiming(applied, 0, false, 0), LiveTiming::kHold);    // no rows
  EXPECT_EQ(LiveInputTiming(applied, 0, true, 500), LiveTiming::kNow);
  EXPECT_EQ(LiveInputTiming(applied, 1, true, 500), LiveTiming::kAsDue);  // already shown
}


// ---- The publish grid: the workers push only the steps some consumer takes.

TEST(PublishGrid, TheCoarsestGridThatHoldsEveryConsumersRows) {
  const long long cap = 100;  // 10 ms at T = 0.1 ms
  const double T = 1e-4;
  EXPECT_EQ(PublishGrid({1 / (1000 * T)}, cap), 10);                  // 1 kHz rows
  EXPECT_EQ(PublishGrid({1 / (1000 * T), 1 / (500 * T)}, cap), 10);   // 1 kHz and 500 Hz: gcd(10, 20)
  EXPECT_EQ(PublishGrid({1 / (400 * T), 1 / (250 * T)}, cap), 5);     // gcd(25, 40)
  EXPECT_EQ(PublishGrid({1 / (1000 * T), 1 / (3000 * T)}, cap), 1);   // 3.33 steps: every step
  EXPECT_EQ(PublishGrid({1 / (10000 * T)}, cap), 1);                  // full rate
  EXPECT_EQ(PublishGrid({1 / (20000 * T)}, cap), 1);                  // above full rate
  EXPECT_EQ(PublishGrid({}, cap), cap);                               // nobody: the longest gap
  EXPECT_EQ(PublishGrid({1 / (1 * T)}, cap), 100);                    // 10000 steps: its largest divisor <= cap
  EXPECT_EQ(PublishGrid({1 / (7 * T)}, cap), 1);                      // 1428.57 steps
  EXPECT_EQ(PublishGrid({30000}, cap), 100);
  EXPECT_EQ(PublishGrid({997}, cap), 1);                              // a prime above the cap
  EXPECT_EQ(PublishGrid({10}, 0), 1);
}

// With files off (the rows in memory) and on (the rows read back from the file).
class PublishGridRecording : public ::testing::TestWithParam<bool> {};

TEST_P(PublishGridRecording, TheRowsAClientAndTheRecordingGetAreTheCoresOnTheirGrid) {
  ServerConfig config;
  const auto dir = std::filesystem::temp_directory_path() / ("haptics-grid-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  config.recording.dir = GetParam() ? dir.string() : "";
  RtLoop rt{Options(2)};
  Experiments reg{config, rt};
  FoxgloveHub hub;
  Publisher pub{reg, config, hub};
  reg.Create(CreateRequest{.id = "grid"});
  auto sub = std::make_shared<Subscriber>();
  sub->sample_hz = 500;   // every 20 steps; the recording (1 kHz) every 10: grid 10
  sub->frame_hz = 1000;
  sub->frame = TelemetryFrameBuilder(TelemetryFormat::kBinary64);
  std::mutex mu;
  std::vector<double> client_t;
  sub->send = [&](std::shared_ptr<const std::string> f, bool telemetry, int rows) {
    sub->transit_frames -= 1;
    sub->transit_bytes -= static_cast<std::int64_t>(f->size());
    if (!telemetry) return;
    const std::size_t header = BinaryHeaderBytes(4);  // "grid"
    std::lock_guard lock(mu);
    for (int i = 0; i < rows; ++i) {
      double t;
      std::memcpy(&t, f->data() + header + 8 * static_cast<std::size_t>(i), 8);  // column t first
      client_t.push_back(t);
    }
  };
  reg.Subscribe("grid", sub);
  rt.Start();
  Slot* slot = nullptr;
  for (const auto& [e, subs] : reg.SnapshotAll()) {
    if (e->id == "grid") slot = e->slot.get();
  }
  ASSERT_NE(slot, nullptr);
  std::shared_ptr<Recording> recording;
  for (const auto& [e, subs] : reg.SnapshotAll()) {
    if (e->id == "grid") recording = e->recording;
  }
  for (int i = 0; i < 400 && recording->info().rows < 300; ++i) pub.PublishOnce(MonotonicNs()), SleepMs(2);
  EXPECT_EQ(slot->publish_every.load(), 10);
  rt.Stop();
  reg.DrainReturned();
  EXPECT_EQ(recording->info().on_disk, GetParam());
  EXPECT_EQ(recording->ResidentBytes() == 0, GetParam());  // on disk, no row in memory
  // Independent reference: the core stepped directly; the recording holds steps 0, 10, 20, ...
  const auto rows = recording->Rows();
  ASSERT_GE(rows.size(), 300u);
  EXPECT_EQ(rows.size(), recording->info().rows);
  Experiment direct(LoadExperimentConfig(DefaultConfigJson()));
  std::vector<TelemetryValues> expected;
  for (std::size_t k = 0; expected.size() < rows.size(); ++k) {
    const TelemetryValues v = ToValues(direct.Step());
    if (k % 10 == 0) expected.push_back(v);
  }
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const TelemetryValues v = ToValues(rows[i]);
    ASSERT_EQ(std::memcmp(v.data(), expected[i].data(), sizeof v), 0) << "row " << i;
  }
  // The client's rows: 20 steps apart, each on the grid, none missing.
  std::lock_guard lock(mu);
  ASSERT_GT(client_t.size(), 100u);
  for (std::size_t i = 1; i < client_t.size(); ++i) {
    ASSERT_EQ(std::llround((client_t[i] - client_t[i - 1]) / 1e-4), 20) << "row " << i;
    ASSERT_EQ(std::llround(client_t[i] / 1e-4) % 10, 0);
  }
  pub.CloseFiles();
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(InMemoryAndOnDisk, PublishGridRecording, ::testing::Bool());

// ---- Recording files: the writer thread keeps every row, in order.

// A recording file read independently of RecordingFile: its text header, then each
// whole row of 23 little-endian doubles (as its CSV line), and the bytes left over.
struct FileContents {
  std::string header;
  std::vector<std::string> rows;
  std::size_t left_over = 0;
};

std::string CsvLine(const TelemetryRecord& r);

FileContents ReadFile(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  FileContents f;
  const std::size_t second = bytes.find('\n', bytes.find('\n') + 1);
  if (second == std::string::npos) return f;
  f.header = bytes.substr(0, second + 1);
  constexpr std::size_t kRow = 23 * sizeof(double);
  std::size_t at = second + 1;
  for (; at + kRow <= bytes.size(); at += kRow) {
    TelemetryValues v;
    std::memcpy(v.data(), bytes.data() + at, kRow);  // x86-64: little-endian
    // Field by field, in kTelemetryFields order (not the record's layout).
    const TelemetryRecord r{v[0],  v[1],  v[2],  v[3],  v[4],  v[5],  v[6],  v[7],  v[8],  v[9],  v[10], v[11],
                            v[12], v[13], v[14], v[15], v[16], v[17], v[18], v[19], v[20], v[21], v[22]};
    f.rows.push_back(CsvLine(r));
  }
  f.left_over = bytes.size() - at;
  return f;
}

const std::string kFileHeader = "haptics-recording 1 float64le 23\n" + CsvHeader();

std::string CsvLine(const TelemetryRecord& r) {
  std::string s;
  AppendCsvRow(s, r);
  s.pop_back();  // '\n'
  return s;
}

// The recording keeps its rows in chunks of 1024: across chunk boundaries, a smaller
// max_rows and a clear, Rows() is every row on the grid in order, up to max_rows.
TEST(Recording, RowsAcrossChunksInOrderUpToMaxRows) {
  constexpr double T = 1e-4;
  Recording rec(RecordingOptions{true, 1000, 2500});  // every 10th step, at most 2500 rows
  std::vector<TelemetryRecord> batch;
  for (int n = 0; n < 40000; ++n) {  // 4 s: 4000 rows on the grid, 2500 kept
    TelemetryRecord r;
    r.t = n * T;
    r.f_h = n;
    batch.push_back(r);
    if (batch.size() == 777) rec.AppendFromPublisher(batch, T), batch.clear();
  }
  rec.AppendFromPublisher(batch, T);
  std::vector<TelemetryRecord> rows = rec.Rows();
  ASSERT_EQ(rows.size(), 2500u);
  for (std::size_t i = 0; i < rows.size(); ++i) ASSERT_EQ(rows[i].f_h, 10.0 * i) << i;
  EXPECT_TRUE(rec.info().full);
  rec.Apply(RecordingOptions{true, 1000, 1500}, false);  // fewer: the first 1500 stay
  rows = rec.Rows();
  ASSERT_EQ(rows.size(), 1500u);
  EXPECT_EQ(rows.back().f_h, 14990.0);
  rec.Apply(RecordingOptions{true, 1000, 3000}, false);  // more again: it goes on after them
  TelemetryRecord next;
  next.t = 4.0;
  next.f_h = -1.0;
  rec.AppendFromPublisher({next}, T);
  rows = rec.Rows();
  ASSERT_EQ(rows.size(), 1501u);
  EXPECT_EQ(rows[1499].f_h, 14990.0);
  EXPECT_EQ(rows[1500].f_h, -1.0);
  rec.Clear();
  EXPECT_TRUE(rec.Rows().empty());
  EXPECT_EQ(rec.info().rows, 0u);
}

// The rings sit on whole 2 MB pages from 1 MB on (haptics/huge_pages.h), and the
// experiment's memory bound states what they take: at the default 8192 records, 8193
// slots of 192 B = 1.57 MB, on one 2 MB page.
TEST(HugePageAllocator, RingsTakeWhole2MbPagesAndTheBoundSaysSo) {
  using A = HugePageAllocator<RtRecord>;
  EXPECT_EQ(sizeof(RtRecord), 192u);
  EXPECT_EQ(A::AllocatedBytes(8193), std::size_t{2} << 20);
  EXPECT_EQ(A::AllocatedBytes(100), 100 * sizeof(RtRecord));            // below 1 MB: as asked
  EXPECT_EQ(A::AllocatedBytes(20000), std::size_t{4} << 20);            // 3.84 MB -> two pages
  A a;
  RtRecord* p = a.allocate(8193);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(p) % (std::uintptr_t{2} << 20), 0u);  // page-aligned
  std::memset(static_cast<void*>(p), 0, A::AllocatedBytes(8193));  // the whole block is usable
  a.deallocate(p, 8193);
  const ServerConfig defaults;
  Recording::Info in_memory{RecordingOptions{true, 1000, 30000}};
  const nlohmann::json bound = MemoryBound(in_memory, defaults.realtime.ring_records, 0, 0, 0);
  EXPECT_EQ(bound["ring_bytes"], 2 << 20);
  EXPECT_EQ(bound["recording_bytes"], 30 * 1024 * 184);  // 30 000 rows: 30 chunks of 1024
  EXPECT_EQ(bound["file_buffer_bytes"], 0);
  Recording::Info on_disk = in_memory;
  on_disk.on_disk = true;
  const nlohmann::json disk = MemoryBound(on_disk, defaults.realtime.ring_records, 0, 0, 0);
  EXPECT_EQ(disk["recording_bytes"], 0);  // the rows are in the file
  EXPECT_GT(disk["file_buffer_bytes"], 0);
}

TEST(RecordingWriter, EveryRowHandedOverReachesTheFileInOrder) {
  const auto dir = std::filesystem::temp_directory_path() / ("haptics-writer-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  auto recording = std::make_shared<Recording>(RecordingOptions{});
  std::vector<std::string> expected;
  {
    RecordingWriter writer;
    writer.Start();
    auto sink = writer.Open(dir / "a.rec", recording);
    std::vector<TelemetryRecord> rows;
    long long n = 0;
    for (int pass = 0; pass < 3000; ++pass) {  // uneven batches, some while the writer drains
      rows.clear();
      for (int k = 0; k < pass % 7; ++k) {
        TelemetryRecord r;
        r.t = static_cast<double>(n) * 1e-3;
        r.x_m = std::sin(static_cast<double>(n));
        ++n;
        rows.push_back(r);
        expected.push_back(CsvLine(r));
      }
      sink->Hand(rows, recording->generation(), MonotonicNs());
      if (pass % 100 == 0) SleepMs(1);
    }
    writer.Stop();  // writes what waits and closes the file
  }
  const FileContents file = ReadFile(dir / "a.rec");
  EXPECT_EQ(file.header, kFileHeader);
  EXPECT_EQ(file.left_over, 0u);
  ASSERT_EQ(file.rows.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) ASSERT_EQ(file.rows[i], expected[i]) << "row " << i;
  EXPECT_EQ(recording->ToJson()["file"]["rows"], static_cast<long long>(expected.size()));
  std::filesystem::remove_all(dir);
}

TEST(RecordingWriter, ARestartDropsTheOldRunAndOnlyAStalledWriterIsStoodInFor) {
  const auto dir = std::filesystem::temp_directory_path() / ("haptics-writer-r-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  auto recording = std::make_shared<Recording>(RecordingOptions{});
  RecordingWriter writer;  // never started: the publisher writes past the bounds itself
  auto sink = writer.Open(dir / "b.rec", recording);
  TelemetryRecord r;
  std::vector<TelemetryRecord> rows(10, r);
  sink->Hand(rows, 0, 0);
  rows.assign(1, r);
  rows[0].t = 42;
  sink->Hand(rows, 1, 1);  // a new run (generation 1): the 10 waiting rows go with the old one
  // A late writer is waited for: rows that have waited less than kHardPendingNs, and
  // fewer than kHardPendingRows, stay in the sink.
  std::vector<TelemetryRecord> many(RecordingSink::kHardPendingRows - 3, r);
  sink->Hand(many, 1, 2);
  sink->Hand(rows, 1, RecordingSink::kHardPendingNs);  // 4095 rows, the oldest handed kHardPendingNs - 1 ago
  EXPECT_EQ(ReadFile(dir / "b.rec").header, kFileHeader);  // the header only (written at the file's opening)
  EXPECT_TRUE(ReadFile(dir / "b.rec").rows.empty());
  // The writer stalled: past kHardPendingNs since the oldest waiting row, written here,
  // with no writer running.
  sink->Hand({}, 1, 1 + RecordingSink::kHardPendingNs);
  EXPECT_EQ(recording->ToJson()["file"]["rows"], static_cast<long long>(2 + many.size()));
  // Past kHardPendingRows too, however young the rows (and written: a flush interval on).
  std::vector<TelemetryRecord> more(RecordingSink::kHardPendingRows, r);
  sink->Hand(more, 1, 1 + RecordingSink::kHardPendingNs + RecordingFile::kFlushInterval);
  const auto before_stop = recording->ToJson()["file"];
  ASSERT_TRUE(before_stop.is_object());
  EXPECT_EQ(before_stop["rows"], static_cast<long long>(2 + many.size() + more.size()));
  writer.Stop();
  const FileContents file = ReadFile(dir / "b.rec");
  ASSERT_EQ(file.rows.size(), 2 + many.size() + more.size());
  EXPECT_EQ(file.rows[0], CsvLine(rows[0]));
  std::filesystem::remove_all(dir);
}

// On disk the file is the recording: what it serves (CSV, rows) is what the same rows
// give in memory, up to max_rows, bit for bit, with no row kept in memory; a clear the
// publisher has not handed over yet serves no row of the old run.
TEST(Recording, OnDiskTheFileServesWhatMemoryWould) {
  constexpr double T = 1e-4;
  const auto dir = std::filesystem::temp_directory_path() / ("haptics-on-disk-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const RecordingOptions options{true, 1000, 2500};  // every 10th step, at most 2500 rows
  auto disk = std::make_shared<Recording>(options);
  Recording memory(options);
  RecordingWriter writer;
  writer.Start();
  auto sink = writer.Open(dir / "d.rec", disk);
  ASSERT_TRUE(sink->opened());
  disk->KeepRowsIn(sink);
  std::vector<TelemetryRecord> batch, on_grid;
  const auto feed = [&](int from, int to) {
    for (int n = from; n < to; ++n) {
      TelemetryRecord r;
      r.t = n * T;
      r.x_s = std::sin(n * 1e-3) * 1e-3;
      r.f_h = n;
      r.k_nn = 1.0 / (n + 1);
      batch.push_back(r);
      if (batch.size() == 777 || n + 1 == to) {
        on_grid.clear();
        disk->AppendFromPublisher(batch, T, &on_grid);
        memory.AppendFromPublisher(batch, T);
        sink->Hand(on_grid, disk->generation(), MonotonicNs());
        batch.clear();
      }
    }
  };
  feed(0, 40000);  // 4 s: 4000 rows on the grid, 2500 served
  EXPECT_EQ(disk->ResidentBytes(), 0);
  EXPECT_GT(memory.ResidentBytes(), 0);
  EXPECT_EQ(disk->info().rows, 2500u);
  EXPECT_TRUE(disk->info().full);
  EXPECT_EQ(disk->ToJson()["memory_bytes"], 0);
  const auto same = [&] {
    const auto ra = disk->Rows(), rb = memory.Rows();
    const std::string a = RecordingCsv(ra), b = RecordingCsv(rb);
    EXPECT_TRUE(a == b) << a.size() << " vs " << b.size() << " bytes";
    ASSERT_EQ(ra.size(), rb.size());
    for (std::size_t i = 0; i < ra.size(); ++i) {
      const TelemetryValues va = ToValues(ra[i]), vb = ToValues(rb[i]);
      ASSERT_EQ(std::memcmp(va.data(), vb.data(), sizeof va), 0) << "row " << i;
    }
  };
  same();
  EXPECT_EQ(disk->Rows().size(), 2500u);
  disk->Apply(RecordingOptions{true, 1000, 1500}, false);  // fewer: the first 1500
  memory.Apply(RecordingOptions{true, 1000, 1500}, false);
  same();
  // The file has every row of the run, beyond max_rows (Rows wrote out what waited).
  EXPECT_EQ(ReadFile(dir / "d.rec").rows.size(), 4000u);
  // A clear not yet handed over: the old run's rows are not served.
  disk->Clear();
  memory.Clear();
  EXPECT_TRUE(disk->Rows().empty());
  feed(40000, 45000);  // the new run: 500 rows
  same();
  EXPECT_EQ(disk->Rows().size(), 500u);
  writer.Stop();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace haptics::server
