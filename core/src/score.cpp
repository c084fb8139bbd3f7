#include "haptics/score.h"

#include <algorithm>
#include <cmath>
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

// Pointwise figures of one estimator over the samples `which` selects.
StiffnessScore ScoreSamples(const std::vector<TelemetryRecord>& records, const std::vector<int>& band, int which,
                            Estimator est, const ScoreOptions& o, ScoreBuffers& buf) {
  StiffnessScore s;
  std::vector<double>& errors = buf.values;
  std::vector<double>& ks = buf.ks;
  errors.clear();
  ks.clear();
  long long wrong = 0;
  for (std::size_t i = 0; i < records.size(); ++i) {
    if (!Selected(band[i], which)) continue;
    ++s.contact;
    const Published k = Of(records[i], est);
    if (!k.ok) continue;
    ++s.identified;
    const double e = RelativeError(k.k, records[i].k_true);
    errors.push_back(e);
    ks.push_back(k.k);
    if (!(e <= o.wrong_error)) ++wrong;
  }
  s.coverage = s.contact > 0 ? static_cast<double>(s.identified) / s.contact : 0.0;
  s.wrong_share = s.identified > 0 ? static_cast<double>(wrong) / s.identified : 0.0;
  s.k_err_p50 = QuantileInPlace(errors, 0.5);
  s.k_err_p90 = QuantileInPlace(errors, 0.9);
  s.k_median = MedianInPlace(ks);
  return s;
}

// The median true stiffness over the samples `which` selects.
double MedianTrue(const std::vector<TelemetryRecord>& records, const std::vector<int>& band, int which,
                  ScoreBuffers& buf) {
  buf.values.clear();
  for (std::size_t i = 0; i < records.size(); ++i) {
    if (Selected(band[i], which)) buf.values.push_back(records[i].k_true);
  }
  return MedianInPlace(buf.values);
}

// First contact until the published k stays within ±identify_error on every identified
// contact sample (every sample with p > 0, from the first contact on).
double TimeToIdentify(const std::vector<TelemetryRecord>& records, Estimator est, double first_contact,
                      const ScoreOptions& o) {
  std::size_t last_bad = 0;
  bool any_bad = false;
  for (std::size_t i = 0; i < records.size(); ++i) {
    const TelemetryRecord& r = records[i];
    const Published k = Of(r, est);
    if (r.p > 0.0 && k.ok && !(RelativeError(k.k, r.k_true) <= o.identify_error)) {
      last_bad = i;
      any_bad = true;
    }
  }
  for (std::size_t i = any_bad ? last_bad + 1 : 0; i < records.size(); ++i) {
    if (records[i].p > 0.0 && Of(records[i], est).ok) return records[i].t - first_contact;
  }
  return std::numeric_limits<double>::infinity();
}

EstimatorScores ScoreAll(const std::vector<TelemetryRecord>& records, const std::vector<int>& band, int which,
                         const ScoreOptions& o, ScoreBuffers& buf) {
  EstimatorScores out;
  for (Estimator e : kEstimators) out[e] = ScoreSamples(records, band, which, e, o, buf);
  return out;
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
  score.k = ScoreAll(records, band, kAllContact, o, buffers);
  for (Estimator e : kEstimators) score.k[e].t_identify_s = TimeToIdentify(records, e, score.first_contact, o);
  score.k_true = MedianTrue(records, band, kAllContact, buffers);
  std::vector<double> lower{0.0};
  if (band_spec.thirds) {
    lower = {0.0, p_max / 3.0, 2.0 * p_max / 3.0};
  } else {
    lower.insert(lower.end(), band_spec.edges.begin(), band_spec.edges.end());
  }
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
