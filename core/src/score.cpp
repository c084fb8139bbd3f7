#include "haptics/score.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <limits>

namespace haptics {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Published {
  double k;
  bool ok;
};

Published Of(const TelemetryRecord& r, Estimator e) {
  switch (e) {
    case Estimator::kSmnn: return {r.k_nn, r.k_ok != 0.0};
    case Estimator::kRls: return {r.k_rls, r.k_rls_ok != 0.0};
    case Estimator::kHuntCrossley: return {r.k_hc, r.k_hc_ok != 0.0};
  }
  return {kNaN, false};
}

double RelativeError(double k, double k_true) { return std::abs(k / k_true - 1.0); }

// band[i]: the band of sample i when it is a contact sample, else kNoContact; `which` a
// band or kAllContact.
constexpr int kNoContact = -1;
constexpr int kAllContact = -1;

bool Selected(int band, int which) { return which == kAllContact ? band != kNoContact : band == which; }

// The nearest-rank q-quantile and the median of `v`, reordering it (nth_element): the
// values are those of a sorted copy, without the copy.
double QuantileInPlace(std::vector<double>& v, double q) {
  if (v.empty()) return kNaN;
  // Nearest rank: the smallest value with at least q·N values at or below it.
  const double rank = std::ceil(std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size()));
  const std::size_t k = rank < 1.0 ? 0 : static_cast<std::size_t>(rank) - 1;
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

double MedianInPlace(std::vector<double>& v) {
  if (v.empty()) return kNaN;
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  if (v.size() % 2 == 1) return v[mid];
  const double upper = v[mid];
  return 0.5 * (upper + *std::max_element(v.begin(), v.begin() + mid));
}

// Pointwise figures of every estimator over the samples `which` selects, in one pass
// over the records (a sweep's records are tens of MB: each pass is a trip to memory).
EstimatorScores ScoreAll(const std::vector<TelemetryRecord>& records, const std::vector<int>& band, int which,
                         const ScoreOptions& o, ScoreBuffers& buf) {
  constexpr std::size_t kCount = std::size(kEstimators);
  long long contact = 0;
  std::array<long long, kCount> identified{}, wrong{};
  for (std::size_t e = 0; e < kCount; ++e) {  // at most one value per sample: no growing
    buf.errors[e].clear();
    buf.ks[e].clear();
    buf.errors[e].reserve(records.size());
    buf.ks[e].reserve(records.size());
  }
  for (std::size_t i = 0; i < records.size(); ++i) {
    if (!Selected(band[i], which)) continue;
    ++contact;
    for (std::size_t e = 0; e < kCount; ++e) {
      const Published k = Of(records[i], kEstimators[e]);
      if (!k.ok) continue;
      ++identified[e];
      const double err = RelativeError(k.k, records[i].k_true);
      buf.errors[e].push_back(err);
      buf.ks[e].push_back(k.k);
      if (!(err <= o.wrong_error)) ++wrong[e];
    }
  }
  EstimatorScores out;
  for (std::size_t e = 0; e < kCount; ++e) {
    StiffnessScore& s = out[kEstimators[e]];
    s.contact = contact;
    s.identified = identified[e];
    s.coverage = contact > 0 ? static_cast<double>(identified[e]) / contact : 0.0;
    s.wrong_share = identified[e] > 0 ? static_cast<double>(wrong[e]) / identified[e] : 0.0;
    s.k_err_p50 = QuantileInPlace(buf.errors[e], 0.5);
    s.k_err_p90 = QuantileInPlace(buf.errors[e], 0.9);
    s.k_median = MedianInPlace(buf.ks[e]);
  }
  return out;
}

// The median true stiffness over the samples `which` selects.
double MedianTrue(const std::vector<TelemetryRecord>& records, const std::vector<int>& band, int which,
                  ScoreBuffers& buf) {
  buf.k_true.clear();
  buf.k_true.reserve(records.size());
  for (std::size_t i = 0; i < records.size(); ++i) {
    if (Selected(band[i], which)) buf.k_true.push_back(records[i].k_true);
  }
  return MedianInPlace(buf.k_true);
}

// For each estimator: first contact until the published k stays within ±identify_error
// on every identified contact sample (every sample with p > 0, from the first contact
// on). One pass finds each estimator's last sample outside the band.
void SetTimesToIdentify(const std::vector<TelemetryRecord>& records, double first_contact, const ScoreOptions& o,
                        EstimatorScores& scores) {
  constexpr std::size_t kCount = std::size(kEstimators);
  std::array<std::size_t, kCount> last_bad{};
  std::array<bool, kCount> any_bad{};
  for (std::size_t i = 0; i < records.size(); ++i) {
    const TelemetryRecord& r = records[i];
    if (!(r.p > 0.0)) continue;
    for (std::size_t e = 0; e < kCount; ++e) {
      const Published k = Of(r, kEstimators[e]);
      if (k.ok && !(RelativeError(k.k, r.k_true) <= o.identify_error)) {
        last_bad[e] = i;
        any_bad[e] = true;
      }
    }
  }
  for (std::size_t e = 0; e < kCount; ++e) {
    double& t = scores[kEstimators[e]].t_identify_s;
    t = std::numeric_limits<double>::infinity();
    for (std::size_t i = any_bad[e] ? last_bad[e] + 1 : 0; i < records.size(); ++i) {
      if (records[i].p > 0.0 && Of(records[i], kEstimators[e]).ok) {
        t = records[i].t - first_contact;
        break;
      }
    }
  }
}

}  // namespace

const char* EstimatorName(Estimator e) {
  switch (e) {
    case Estimator::kSmnn: return "smnn";
    case Estimator::kRls: return "rls";
    case Estimator::kHuntCrossley: return "hc";
  }
  return "?";
}

const StiffnessScore& EstimatorScores::operator[](Estimator e) const {
  return e == Estimator::kSmnn ? smnn : e == Estimator::kRls ? rls : hc;
}
StiffnessScore& EstimatorScores::operator[](Estimator e) {
  return e == Estimator::kSmnn ? smnn : e == Estimator::kRls ? rls : hc;
}

double Median(std::vector<double> v) { return MedianInPlace(v); }

double Quantile(std::vector<double> v, double q) { return QuantileInPlace(v, q); }

RunScore ScoreRun(const std::vector<TelemetryRecord>& records, const BandSpec& band_spec, const ScoreOptions& o) {
  ScoreBuffers buffers;
  return ScoreRun(records, band_spec, o, buffers);
}

RunScore ScoreRun(const std::vector<TelemetryRecord>& records, const BandSpec& band_spec, const ScoreOptions& o,
                  ScoreBuffers& buffers) {
  RunScore score;
  std::vector<int>& band = buffers.band;
  band.assign(records.size(), kNoContact);
  double first_contact = -1.0, contact_start = -1.0, p_max = 0.0;
  for (std::size_t i = 0; i < records.size(); ++i) {
    const TelemetryRecord& r = records[i];
    score.peak_force = std::max(score.peak_force, r.f_e);
    if (r.p > 0.0) {
      if (first_contact < 0.0) first_contact = r.t;
      if (contact_start < 0.0) contact_start = r.t;
    } else {
      contact_start = -1.0;
    }
    if (r.p > 0.0 && r.t >= o.settle_after) {
      band[i] = 0;  // contact; its band below
      p_max = std::max(p_max, r.p);
      // Tracking: in settled contact only (after a re-contact's impact transient).
      if (r.t - contact_start >= o.contact_settle) {
        score.max_pos_err = std::max(score.max_pos_err, std::abs(r.x_m - r.x_s));
        score.max_force_err = std::max(score.max_force_err, std::abs(r.f_h - r.f_e));
      }
    }
  }
  score.first_contact = std::max(first_contact, 0.0);

  // Stiffness, pointwise, over all contact and per band.
  const EstimatorScores all = ScoreAll(records, band, kAllContact, o, buffers);
  score.k = all;
  SetTimesToIdentify(records, score.first_contact, o, score.k);
  score.k_true = MedianTrue(records, band, kAllContact, buffers);
  std::vector<double> lower{0.0};
  if (band_spec.thirds) {
    lower = {0.0, p_max / 3.0, 2.0 * p_max / 3.0};
  } else {
    lower.insert(lower.end(), band_spec.edges.begin(), band_spec.edges.end());
  }
  if (lower.size() == 1) {
    score.bands.push_back({0.0, p_max, score.k_true, all});  // one band: all contact
  } else {
    for (std::size_t i = 0; i < records.size(); ++i) {
      if (band[i] == kNoContact) continue;
      band[i] = static_cast<int>(std::lower_bound(lower.begin() + 1, lower.end(), records[i].p) - lower.begin()) -
                1;  // lower[b] < p ≤ lower[b + 1]
    }
    for (std::size_t b = 0; b < lower.size(); ++b) {
      const double hi = b + 1 < lower.size() ? lower[b + 1] : p_max;
      const int which = static_cast<int>(b);
      const double k_true = MedianTrue(records, band, which, buffers);
      score.bands.push_back({lower[b], hi, k_true, ScoreAll(records, band, which, o, buffers)});
    }
  }

  // Training residual: the last sample after first contact with |S| at or above the bound.
  const double bound = o.converged_fraction * score.peak_force;
  double last_bad = score.first_contact;
  for (const TelemetryRecord& r : records) {
    if (r.t >= score.first_contact && std::abs(r.s) >= bound) last_bad = r.t;
  }
  score.residual.convergence_s = last_bad - score.first_contact;
  double sum_sq = 0.0;
  long long n_after = 0;
  for (const TelemetryRecord& r : records) {
    if (r.t > last_bad) {
      sum_sq += r.s * r.s;
      ++n_after;
    }
  }
  score.residual.rmse = n_after > 0 ? std::sqrt(sum_sq / n_after) : kNaN;
  return score;
}

}  // namespace haptics
