#include "smnn_kernel.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>

namespace haptics::detail {
namespace {

// tanh through one exp, 1 − 2/(e^{2a} + 1): about half the cost of std::tanh, and the
// step's costliest call (one per neuron). |a| is clamped at 20, where tanh is 1 to
// double precision, so e^{2a} cannot overflow; the absolute error is below 1e-16.
inline double Tanh(double a) {
  const double clamped = std::clamp(a, -20.0, 20.0);
  return 1.0 - 2.0 / (std::exp(2.0 * clamped) + 1.0);
}

// Four doubles, as GCC and Clang vector extensions: each operator is the IEEE operation
// on every lane, exactly as on a scalar. The compiler maps it to one AVX register or to
// two SSE2 registers.
using V4 = double __attribute__((vector_size(32)));
constexpr int kLanes = 4;

[[gnu::always_inline]] inline V4 Load(const double* p) {
  V4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
[[gnu::always_inline]] inline void Store(double* p, V4 v) { std::memcpy(p, &v, sizeof v); }

// The kernels take their arrays as restrict pointers (W1, W2, P, the evaluation and the
// vectors passed in never overlap). Neurons go four at a time, then one at a time for
// the rest. kN > 0: the neuron count is that constant (loops unroll, accumulators stay
// in registers); kN = 0: it is the run-time n.
template <int kN>
[[gnu::always_inline]] inline ForwardSums ForwardKernel(int n_runtime, const double* __restrict w1,
                                                        const double* __restrict w2, const double* __restrict rows,
                                                        double x0, double x1, bool bias, double* __restrict tau,
                                                        double* __restrict g) {
  const int n = kN > 0 ? kN : n_runtime;
  const int blocks = n / kLanes, vector_end = blocks * kLanes;
  const double* w1x = w1;  // W1 is column-major n × p: the x, ẋ and bias columns
  const double* w1v = w1 + n;
  const double* w1b = w1 + 2 * n;
  for (int i = 0; i < n; ++i) {
    double a = w1x[i] * x0 + w1v[i] * x1;
    if (bias) a += w1b[i];
    tau[i] = Tanh(a);  // (8)
  }
  double out[kMaxNeurons], gain_x[kMaxNeurons], gain_v[kMaxNeurons];
  for (int b = 0; b < vector_end; b += kLanes) {
    const V4 t = Load(tau + b), wx = Load(w1x + b), wo = Load(w2 + b);
    Store(out + b, wo * t);
    const V4 slope = 1.0 - t * t;  // f'(a_i)
    Store(g + b, slope * wx);      // ∂τ_i/∂x·scale
    const V4 gain = wo * slope;
    Store(gain_x + b, gain * wx);
    Store(gain_v + b, gain * Load(w1v + b));
  }
  for (int i = vector_end; i < n; ++i) {
    const double t = tau[i];
    out[i] = w2[i] * t;
    const double slope = 1.0 - t * t;
    g[i] = slope * w1x[i];
    const double gain = w2[i] * slope;
    gain_x[i] = gain * w1x[i];
    gain_v[i] = gain * w1v[i];
  }
  ForwardSums sums;  // sequential: the order of the sums is part of the result
  for (int i = 0; i < n; ++i) {
    sums.force += out[i];  // (9)
    sums.dx += gain_x[i];
    sums.dv += gain_v[i];
  }
  if (rows != nullptr) {
    // (gᵀP)_j = Σ_i g_i P_ij in order of i, all j at once over the rows of P.
    V4 pg[kMaxNeurons / kLanes];
    double pg_rest[kLanes];
    for (int b = 0; b < blocks; ++b) pg[b] = V4{0.0, 0.0, 0.0, 0.0};
    for (int j = vector_end; j < n; ++j) pg_rest[j - vector_end] = 0.0;
    for (int i = 0; i < n; ++i) {
      const double gi = g[i];
      const double* row = rows + static_cast<std::ptrdiff_t>(i) * n;
      for (int b = 0; b < blocks; ++b) pg[b] += Load(row + b * kLanes) * gi;
      for (int j = vector_end; j < n; ++j) pg_rest[j - vector_end] += row[j] * gi;
    }
    double terms[kMaxNeurons];
    for (int b = 0; b < blocks; ++b) Store(terms + b * kLanes, Load(g + b * kLanes) * pg[b]);
    for (int j = vector_end; j < n; ++j) terms[j] = g[j] * pg_rest[j - vector_end];
    for (int j = 0; j < n; ++j) sums.gpg += terms[j];
  }
  return sums;
}

template <int kN>
[[gnu::always_inline]] inline void TimesKernel(int n_runtime, const double* __restrict columns,
                                               const double* __restrict h, double* __restrict out) {
  const int n = kN > 0 ? kN : n_runtime;
  const int blocks = n / kLanes, vector_end = blocks * kLanes;
  V4 acc[kMaxNeurons / kLanes];
  for (int b = 0; b < blocks; ++b) acc[b] = V4{0.0, 0.0, 0.0, 0.0};
  for (int i = vector_end; i < n; ++i) out[i] = 0.0;
  for (int j = 0; j < n; ++j) {
    const double hj = h[j];
    const double* column = columns + static_cast<std::ptrdiff_t>(j) * n;
    for (int b = 0; b < blocks; ++b) acc[b] += Load(column + b * kLanes) * hj;
    for (int i = vector_end; i < n; ++i) out[i] += column[i] * hj;
  }
  for (int b = 0; b < blocks; ++b) Store(out + b * kLanes, acc[b]);
}

// P_ij ← (P_ij − a_i b_j)·f over one storage order: `outer` indexes the contiguous runs
// (columns of the column-major P with u = a, w = b; rows of the copy with u = b, w = a).
template <int kN>
[[gnu::always_inline]] inline void RankOne(int n, double* __restrict p, const double* __restrict inner,
                                           const double* __restrict outer, double f, bool inner_first) {
  const int blocks = (kN > 0 ? kN : n) / kLanes, vector_end = blocks * kLanes;
  for (int k = 0; k < n; ++k) {
    double* run = p + static_cast<std::ptrdiff_t>(k) * n;
    const double o = outer[k];
    // The product a_i b_j in the operand order of the scalar form (commutative anyway).
    for (int b = 0; b < blocks; ++b) {
      const V4 u = Load(inner + b * kLanes);
      Store(run + b * kLanes, (Load(run + b * kLanes) - (inner_first ? u * o : o * u)) * f);
    }
    for (int i = vector_end; i < n; ++i) run[i] = (run[i] - (inner_first ? inner[i] * o : o * inner[i])) * f;
  }
}

template <int kN>
[[gnu::always_inline]] inline void UpdateKernel(int n_runtime, double* __restrict columns, double* __restrict rows,
                                                const double* __restrict a, const double* __restrict b, double f) {
  const int n = kN > 0 ? kN : n_runtime;
  RankOne<kN>(n, columns, a, b, f, true);  // column j: P_ij for all i
  RankOne<kN>(n, rows, b, a, f, false);    // row i of the copy: P_ij for all j
}

template <int kN>
[[gnu::always_inline]] inline ForwardSums Forward(const SmnnState& s, int n, bool bias, bool information,
                                                  SmnnEval& e) {
  return ForwardKernel<kN>(n, s.w1.data(), s.w2.data(), information ? s.metric_rows.data() : nullptr, e.input(0),
                           e.input(1), bias, e.hidden.data(), e.slope_x.data());
}

constexpr int kTableNeurons = 12;  // Table I

#define HAPTICS_KERNEL_SET(SUFFIX, ATTR)                                                                    \
  ATTR ForwardSums Forward##SUFFIX(const SmnnState& s, int n, bool bias, bool information, SmnnEval& e) {  \
    return n == kTableNeurons ? Forward<kTableNeurons>(s, n, bias, information, e)                         \
                              : Forward<0>(s, n, bias, information, e);                                    \
  }                                                                                                         \
  ATTR void Times##SUFFIX(const SmnnState& s, int n, const double* h, double* out) {                        \
    const double* p = s.metric.data();                                                                      \
    n == kTableNeurons ? TimesKernel<kTableNeurons>(n, p, h, out) : TimesKernel<0>(n, p, h, out);           \
  }                                                                                                         \
  ATTR void Update##SUFFIX(SmnnState& s, int n, const double* a, const double* b, double f) {               \
    double* columns = s.metric.data();                                                                      \
    double* rows = s.metric_rows.data();                                                                    \
    n == kTableNeurons ? UpdateKernel<kTableNeurons>(n, columns, rows, a, b, f)                             \
                       : UpdateKernel<0>(n, columns, rows, a, b, f);                                        \
  }                                                                                                         \
  constexpr SmnnKernels k##SUFFIX##Kernels{Forward##SUFFIX, Times##SUFFIX, Update##SUFFIX};

HAPTICS_KERNEL_SET(Baseline, )

#if defined(__x86_64__) && defined(__GNUC__)
#define HAPTICS_HAVE_AVX2_KERNELS 1
// AVX2 only (4-wide vectors, three-operand forms); FMA stays off so that no
// multiply-add is fused and both paths round identically.
HAPTICS_KERNEL_SET(Avx2, [[gnu::target("avx2")]])
#endif

#undef HAPTICS_KERNEL_SET

}  // namespace

const SmnnKernels& SelectSmnnKernels(SmnnIsa isa) {
#ifdef HAPTICS_HAVE_AVX2_KERNELS
  if (isa == SmnnIsa::kAvx2 || (isa == SmnnIsa::kAuto && __builtin_cpu_supports("avx2"))) return kAvx2Kernels;
#else
  (void)isa;
#endif
  return kBaselineKernels;
}

}  // namespace haptics::detail
