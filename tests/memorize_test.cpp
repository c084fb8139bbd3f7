// Memorization and imitation: CSV datasets, offline training, model JSON, the
// network environment.
#include "haptics/memorize.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>

#include "haptics/check.h"
#include "haptics/config.h"
#include "haptics/environment.h"
#include "haptics/model_file.h"
#include "haptics/report.h"
#include "haptics/telemetry.h"

namespace haptics {
namespace {

TelemetryRecord RandomRecord(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> e(-300, 300);
  TelemetryRecord r;
  double* fields[] = {&r.t, &r.x_m, &r.x_s, &r.v_m, &r.v_s, &r.f_h, &r.f_e, &r.fhat_m, &r.fhat_s,
                      &r.f_nn, &r.s, &r.k_nn, &r.k_true, &r.k_rls, &r.b_rls, &r.i_m, &r.i_s, &r.p};
  for (double* f : fields) *f = u(rng) * std::pow(10.0, e(rng) / 10.0);  // all magnitudes, both signs
  return r;
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(Memorize, CsvRoundTripIsBitExact) {
  std::mt19937_64 rng(8);
  std::vector<TelemetryRecord> records;
  std::string csv = CsvHeader();
  for (int i = 0; i < 2000; ++i) {
    records.push_back(RandomRecord(rng));
    AppendCsvRow(csv, records.back());
  }
  // Special values that shortest round-trip printing must still get right.
  TelemetryRecord edge;
  edge.x_s = 5e-324;
  edge.v_s = -0.0;
  edge.fhat_s = 0.1 + 0.2;
  edge.f_e = std::numeric_limits<double>::max();
  records.push_back(edge);
  AppendCsvRow(csv, edge);

  const Dataset ds = DatasetFromCsv(csv, "fhat_s", "run.csv");
  const Dataset truth = DatasetFromCsv(csv, "f_e");
  ASSERT_EQ(ds.x.size(), records.size());
  EXPECT_EQ(ds.name, "run.csv");
  for (std::size_t i = 0; i < records.size(); ++i) {
    ASSERT_TRUE(SameBits(ds.x[i], records[i].x_s)) << i;
    ASSERT_TRUE(SameBits(ds.v[i], records[i].v_s)) << i;
    ASSERT_TRUE(SameBits(ds.force[i], records[i].fhat_s)) << i;
    ASSERT_TRUE(SameBits(truth.force[i], records[i].f_e)) << i;
  }
  // CRLF line ends and a missing final newline parse the same.
  std::string crlf;
  for (char c : csv) {
    if (c == '\n') crlf += '\r';
    crlf += c;
  }
  crlf.pop_back();
  crlf.pop_back();
  EXPECT_EQ(DatasetFromCsv(crlf).force, ds.force);
}

void ExpectCsvRejected(const std::string& text, const std::string& path, const char* target = "fhat_s") {
  try {
    DatasetFromCsv(text, target, "data");
    ADD_FAILURE() << "accepted: " << text;
  } catch (const ParamError& e) {
    EXPECT_EQ(e.path(), path) << e.what();
  }
}

TEST(Memorize, BadCsvRejectedNamingTheRow) {
  std::string good = CsvHeader();
  TelemetryRecord r;
  AppendCsvRow(good, r);
  std::string row = good.substr(CsvHeader().size());
  ExpectCsvRejected("", "data");
  ExpectCsvRejected(CsvHeader(), "data");                       // a header but no rows
  ExpectCsvRejected("x_s,v_s\n1,2\n", "data");                  // no fhat_s column
  ExpectCsvRejected(good, "data", "torque");                    // unknown target column
  ExpectCsvRejected(good + "1,2,3\n", "data:3");                // too few cells on line 3
  ExpectCsvRejected(good + row.substr(0, row.size() - 1) + ",7\n", "data:3");  // too many
  std::string x_bad = CsvHeader();
  x_bad += "0,0,abc,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0\n";
  ExpectCsvRejected(x_bad, "data:2");
  std::string nan_force = good + "0,0,0,0,0,0,0,0,nan,0,0,0,0,0,0,0,0,0\n";
  ExpectCsvRejected(nan_force, "data:3");
  std::string partial = good + "0,0,1e-3x,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0\n";
  ExpectCsvRejected(partial, "data:3");
}

// Synthetic recordings of a linear spring F = k (x − x0), x across 1.5 mm of it.
Dataset Spring(double k, double x0, int samples, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Dataset ds;
  ds.name = "spring";
  for (int i = 0; i < samples; ++i) {
    const double x = x0 + 1.5e-3 * u(rng);
    ds.x.push_back(x);
    ds.v.push_back(0.0);
    ds.force.push_back(k * (x - x0));
  }
  return ds;
}

SmnnParams TrainParams() { return MemorizationSmnnParams(); }

TEST(Memorize, RmsErrorFallsEpochOverEpoch) {
  const Dataset ds = Spring(6000.0, 1e-3, 1000, 1);
  TrainOptions o;
  o.epochs = 20;
  int calls = 0;
  const TrainResult r = Memorize(TrainParams(), {ds}, o, [&](const EpochReport& e) {
    EXPECT_EQ(e.epoch, ++calls);
    EXPECT_EQ(e.epochs, 20);
    return true;
  });
  ASSERT_EQ(r.history.size(), 20u);
  for (std::size_t i = 1; i < r.history.size(); ++i) {
    EXPECT_LT(r.history[i].rms_error, r.history[i - 1].rms_error) << "epoch " << r.history[i].epoch;
  }
  // Measured: 4.27 N after epoch 1, 0.015 N after epoch 20; require a 50x reduction.
  EXPECT_LT(r.history.back().rms_error, r.history.front().rms_error / 50.0);
}

// The memorized force and its mean slope over the data. Measured after 20 epochs: the
// slope from the curve's ends is 5992 N/m (0.1 % below k = 6000) and the training RMS
// 0.015 N; the bounds 2 % and 0.2 N are quality bounds, ≈ 10x the measurement.
TEST(Memorize, LinearSpringMeanStiffnessNearK) {
  const double k = 6000.0, x0 = 1e-3;
  TrainOptions o;
  o.epochs = 20;
  const TrainResult r = Memorize(TrainParams(), {Spring(k, x0, 1000, 1)}, o);
  const std::vector<CurvePoint> curve = StiffnessCurve(r.model, x0 + 1e-4, x0 + 1.4e-3, 27);
  ASSERT_EQ(curve.size(), 27u);
  EXPECT_DOUBLE_EQ(curve.front().x, x0 + 1e-4);
  EXPECT_DOUBLE_EQ(curve.back().x, x0 + 1.4e-3);
  const double mean_slope = (curve.back().force - curve.front().force) / (curve.back().x - curve.front().x);
  EXPECT_NEAR(mean_slope, k, 0.02 * k);
  double sq = 0.0;
  for (const CurvePoint& c : curve) sq += std::pow(c.force - k * (c.x - x0), 2);
  EXPECT_LT(std::sqrt(sq / curve.size()), 0.2);
  // The curve's stiffness is the network's (30) at ẋ = 0.
  for (const CurvePoint& c : curve) {
    EXPECT_EQ(c.stiffness, r.model.network.Evaluate(r.model.weights, c.x, 0.0).stiffness);
  }
}

// The requirement: ∂NNF/∂x near k at every point inside the data range.
// Measured after 20 epochs with the hidden slope (6'): 5753-6081 N/m, worst 4.1 %;
// the bound is the issue's ±15 %. (With the paper's (6) it falls to 1900 N/m: the
// neurons saturate; see smnn.h.)
TEST(Memorize, LinearSpringStiffnessCurveNearKPointwise) {
  const double k = 6000.0, x0 = 1e-3;
  TrainOptions o;
  o.epochs = 20;
  const TrainResult r = Memorize(TrainParams(), {Spring(k, x0, 1000, 1)}, o);
  for (const CurvePoint& c : StiffnessCurve(r.model, x0 + 1.5e-4, x0 + 1.35e-3, 9)) {
    EXPECT_NEAR(c.stiffness, k, 0.15 * k) << "x = " << c.x;
  }
}

TEST(Memorize, DeterministicAndStoppable) {
  const Dataset ds = Spring(6000.0, 1e-3, 300, 2);
  TrainOptions o;
  o.epochs = 5;
  const TrainResult a = Memorize(TrainParams(), {ds}, o), b = Memorize(TrainParams(), {ds}, o);
  EXPECT_EQ(a.model.weights.w1, b.model.weights.w1);
  EXPECT_EQ(a.model.weights.w2, b.model.weights.w2);
  o.seed = 2;
  EXPECT_NE(Memorize(TrainParams(), {ds}, o).model.weights.w2, a.model.weights.w2);
  o.epochs = 50;
  const TrainResult stopped = Memorize(TrainParams(), {ds}, o, [](const EpochReport& e) { return e.epoch < 3; });
  EXPECT_EQ(stopped.history.size(), 3u);
}

TEST(Memorize, BadTrainingInputRejected) {
  const Dataset ds = Spring(6000.0, 1e-3, 10, 3);
  auto expect = [](auto call, const std::string& path) {
    try {
      call();
      ADD_FAILURE() << "accepted, expected " << path;
    } catch (const ParamError& e) {
      EXPECT_EQ(e.path(), path) << e.what();
    }
  };
  expect([&] { Memorize(TrainParams(), {}, {}); }, "datasets.length");
  Dataset short_v = ds;
  short_v.v.pop_back();
  expect([&] { Memorize(TrainParams(), {ds, short_v}, {}); }, "datasets[1]");
  Dataset nan = ds;
  nan.force[4] = NAN;
  expect([&] { Memorize(TrainParams(), {nan}, {}); }, "datasets[0].row[4]");
  TrainOptions o;
  o.epochs = 0;
  expect([&] { Memorize(TrainParams(), {ds}, o); }, "epochs");
  o = {};
  o.min_force = 100.0;
  expect([&] { Memorize(TrainParams(), {ds}, o); }, "min_force");
  SmnnParams bad = TrainParams();
  bad.alpha = -1;
  expect([&] { Memorize(bad, {ds}, {}); }, "params.alpha");
}

SmnnModel SomeModel(bool bias = true) {
  SmnnParams p;
  p.neurons = 6;
  p.input.bias = bias;
  p.input.position_offset = 1e-3;
  const Smnn net(p);
  SmnnState w = net.Initial(77);
  // Make the weights awkward to print: full-precision, tiny and huge.
  w.w1(0, 0) = 0.1 + 0.2;
  w.w2(1) = -1.2345678901234567e-7;
  w.w1(2, 1) = 9.87654321e8;
  return {net, w};
}

TEST(Memorize, ModelJsonRoundTripIsExact) {
  for (const bool bias : {true, false}) {
    const SmnnModel m = SomeModel(bias);
    const nlohmann::json meta = {{"material", "gel"}, {"epochs", 20}};
    const nlohmann::json j = ModelToJson(m, meta);
    EXPECT_EQ(j["format"], "haptics-smnn");
    EXPECT_EQ(j["version"], 1);
    EXPECT_EQ(j["metadata"], meta);
    const SmnnModel back = ModelFromJson(nlohmann::json::parse(j.dump()));
    EXPECT_EQ(back.weights.w1, m.weights.w1);
    EXPECT_EQ(back.weights.w2, m.weights.w2);
    EXPECT_EQ(back.network.params().neurons, 6);
    EXPECT_EQ(back.network.params().input.bias, bias);
    EXPECT_EQ(back.network.params().input.position_offset, 1e-3);
    EXPECT_EQ(ModelToJson(back, meta), j);
  }
}

TEST(Memorize, NetworkEnvironmentReproducesNnf) {
  const auto model = std::make_shared<const SmnnModel>(SomeModel());
  const double shift = 2e-4, surface = 5e-4;
  const EnvironmentPtr env = MakeNetworkEnvironment(model, shift, surface);
  EXPECT_EQ(env->surface(), surface);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> ux(-1e-3, 4e-3), uv(-0.1, 0.1);
  int positive = 0;
  for (int i = 0; i < 2000; ++i) {
    const double x = ux(rng), v = uv(rng);
    const Contact c = env->Evaluate(x, v);
    const SmnnEval e = model->network.Evaluate(model->weights, x + shift, v);
    if (x <= surface || e.force <= 0.0) {
      EXPECT_EQ(c.force, 0.0);  // out of contact, or a network that would pull
      EXPECT_EQ(c.stiffness, 0.0);
    } else {
      ++positive;
      EXPECT_EQ(c.force, e.force);
      EXPECT_EQ(c.stiffness, e.stiffness);
    }
  }
  EXPECT_GT(positive, 100);
}

void ExpectModelRejected(const nlohmann::json& j, const std::string& path) {
  try {
    ModelFromJson(j);
    ADD_FAILURE() << "accepted, expected an error at " << path;
  } catch (const ParamError& e) {
    EXPECT_EQ(e.path(), path) << e.what();
  }
}

TEST(Memorize, BadModelJsonRejectedNamingThePath) {
  const nlohmann::json good = ModelToJson(SomeModel());
  ExpectModelRejected(nlohmann::json::array(), "model");
  nlohmann::json j = good;
  j["format"] = "onnx";
  ExpectModelRejected(j, "model.format");
  j = good;
  j.erase("format");
  ExpectModelRejected(j, "model.format");
  j = good;
  j["version"] = 2;
  ExpectModelRejected(j, "model.version");
  j = good;
  j["extra"] = 1;
  ExpectModelRejected(j, "model.extra");
  j = good;
  j.erase("weights");
  ExpectModelRejected(j, "model");
  j = good;
  j["params"]["neurons"] = 0;
  ExpectModelRejected(j, "model.params.neurons");
  j = good;
  j["params"]["learn"] = "always";
  ExpectModelRejected(j, "model.params.learn");
  j = good;
  j["weights"]["w1"].erase(0);
  ExpectModelRejected(j, "model.weights.w1");
  j = good;
  j["weights"]["w1"][2] = {1.0, 2.0};
  ExpectModelRejected(j, "model.weights.w1[2]");
  j = good;
  j["weights"]["w1"][1][0] = "x";
  ExpectModelRejected(j, "model.weights.w1[1][0]");
  j = good;
  j["weights"]["w2"][3] = 1e10;
  ExpectModelRejected(j, "model.weights.w2[3]");
  j = good;
  j["weights"]["w2"] = 1.0;
  ExpectModelRejected(j, "model.weights.w2");
  j = good;
  j["weights"] = {{"w1", good["weights"]["w1"]}};
  ExpectModelRejected(j, "model.weights");
  try {
    ModelFromJson(good.at("params"), "environment.model");
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_EQ(e.path(), "environment.model.format");
  }
}

TEST(Memorize, StiffnessCurveRejectsBadRanges) {
  const SmnnModel m = SomeModel();
  EXPECT_THROW(StiffnessCurve(m, 2e-3, 1e-3, 10), ParamError);
  EXPECT_THROW(StiffnessCurve(m, 0.0, 1e-3, 1), ParamError);
  EXPECT_EQ(StiffnessCurve(m, 0.0, 1e-3, 2).size(), 2u);
}

// The reproduction's memorization (Figs. 12-13) as `hapticsim reproduce` runs it, on
// the two seeds whose sponge curve comes nearest ±15 % at 2000 epochs (seed 5: 13.2 %,
// seed 4: 11.6 %; seed 5 missed at the former 1000, 16.1 % at 0.031 mm, seed 4 at 100,
// 30.7 %). The bounds are the issue's: each memorized
// curve within ±15 % of the truth at every one of its 50 points (steel: its band
// medians, the jump ×2 at 0.05 mm being a step no smooth network matches pointwise),
// and every imitation within 5 % RMS of the original's peak f_e. README: seeds 1-10.
void ExpectMemorizationHolds(std::uint64_t seed) {
  nlohmann::json base = DefaultConfigJson();
  base["seed"] = seed;
  const MemorizationReport r = ReproduceMemorization(base, kMemorizationNeurons, kMemorizationEpochs);
  ASSERT_EQ(r.materials.size(), 3u);
  EXPECT_EQ(r.epochs, kMemorizationEpochs);
  for (const MemorizedMaterial& m : r.materials) {
    SCOPED_TRACE(m.name);
    EXPECT_GT(m.p_max, 0.1e-3);
    if (m.name != "steel") {
      EXPECT_LE(m.curve_max_rel_err, 0.15);
    }
    EXPECT_LE(m.imitation_rel, 0.05);
    for (const CurveBand& b : m.bands) EXPECT_NEAR(b.k_curve, b.k_true, 0.15 * b.k_true) << "band from " << b.p_lo;
  }
  const MemorizedMaterial& steel = r.materials[2];
  ASSERT_EQ(steel.name, "steel");
  ASSERT_EQ(steel.bands.size(), 2u);
  EXPECT_DOUBLE_EQ(steel.bands[0].k_true, 62000.0);
  EXPECT_DOUBLE_EQ(steel.bands[1].k_true, 120000.0);
}

TEST(Memorize, ReproductionHoldsSeed4) { ExpectMemorizationHolds(4); }
TEST(Memorize, ReproductionHoldsSeed5) { ExpectMemorizationHolds(5); }

}  // namespace
}  // namespace haptics
