#include "smnn_kernel.h"

#include <cstddef>
#include <cstring>

namespace haptics::detail {
namespace {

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

using V4Bits = long long __attribute__((vector_size(32)));

[[gnu::always_inline]] inline V4 Select(V4Bits mask, V4 yes, V4 no) {
  return (V4)(((V4Bits)yes & mask) | ((V4Bits)no & ~mask));
}

// tanh on four lanes (Tanh4), f = tanh of (8), with a relative error of a few units in the last
// place everywhere (tests: SmnnKernel.TanhIsWithinRoundingOfTheExactValue):
//
//   tanh|a| = −m / (m + 2),  m = e^{−2|a|} − 1,  sign restored from a
//
// with |a| clamped at 20 (tanh is 1 to double precision there). e^y − 1 for y = −2|a|:
// y = k ln2 + r, |r| ≤ ln2/2 (k rounded to nearest; ln2 in two parts, the first with
// trailing zeros so that k·ln2_hi is exact), e^r − 1 = r·q(r) with q the Taylor series
// of (e^r − 1)/r through r¹² (truncation below 2e-17 relative), and
// m = 2^k·(e^r − 1) + (2^k − 1), exact scaling, which is e^r − 1 itself when k = 0, so
// small |a| keep their full relative accuracy. NaN propagates, ±0 and ±inf map to
// ±0 and ±1. Only +, −, ×, ÷ and bit operations: the result is the same on every
// instruction set.
//
// TanhBlocks<B> takes B vectors at once, each step applied to all of them before the
// next: each constant is then broadcast once and used B times while live (one block at
// a time, the compiler kept every constant for the next block and spilled most of them
// to the stack: about 50 instructions a forward pass at 12 neurons), and the B Horner
// chains overlap. Every lane's arithmetic is the same as one block alone.
template <int B>
[[gnu::always_inline]] inline void TanhBlocks(V4* v) {
  constexpr double kClamp = 20.0;
  constexpr double kLog2e = 0x1.71547652b82fep0;
  constexpr double kLn2Hi = 0x1.62e42fee00000p-1;  // 33 significant bits
  constexpr double kLn2Lo = 0x1.a39ef35793c76p-33;
  constexpr double kRound = 0x1.8p52;  // adding it rounds |x| < 2^51 to an integer
  constexpr long long kSign = static_cast<long long>(0x8000000000000000ULL);
  // Σ_{j=0}^{12} r^j/(j+1)!, highest power first (Horner).
  constexpr double kTaylor[] = {1.0 / 6227020800.0, 1.0 / 479001600.0, 1.0 / 39916800.0, 1.0 / 3628800.0,
                                1.0 / 362880.0,     1.0 / 40320.0,     1.0 / 5040.0,     1.0 / 720.0,
                                1.0 / 120.0,        1.0 / 24.0,        1.0 / 6.0,        0.5,
                                1.0};
  V4Bits sign[B], k_bits[B];
  V4 r[B], q[B];
  for (int i = 0; i < B; ++i) {
    sign[i] = (V4Bits)v[i] & kSign;
    V4 x = (V4)((V4Bits)v[i] & ~kSign);  // |a|
    x = Select(x > kClamp, V4{} + kClamp, x);
    const V4 y = -2.0 * x;  // exact
    V4 kd = y * kLog2e + kRound;
    k_bits[i] = (V4Bits)kd;  // k in the low bits
    kd -= kRound;            // k as a double, exact
    r[i] = (y - kd * kLn2Hi) - kd * kLn2Lo;
    q[i] = V4{} + kTaylor[0];
  }
  for (int j = 1; j < 13; ++j) {
    for (int i = 0; i < B; ++i) q[i] = q[i] * r[i] + kTaylor[j];
  }
  for (int i = 0; i < B; ++i) {
    const V4 em1 = r[i] * q[i];                                      // e^r − 1
    const V4 scale = (V4)((k_bits[i] << 52) + (1023LL << 52));       // 2^k, −58 ≤ k ≤ 0
    const V4 m = scale * em1 + (scale - 1.0);                        // e^y − 1
    const V4 t = -m / (m + 2.0);                                     // ≥ 0
    v[i] = (V4)(((V4Bits)t & ~kSign) | sign[i]);
  }
}

[[gnu::always_inline]] inline V4 Tanh4(V4 a) {
  TanhBlocks<1>(&a);
  return a;
}

// Σ of the four lanes, in a fixed order.
[[gnu::always_inline]] inline double Sum(V4 v) { return (v[0] + v[1]) + (v[2] + v[3]); }

// The kernels take their arrays as restrict pointers (W1, W2, P, the evaluation and the
// vectors passed in never overlap). Neurons go four at a time, then one at a time for
// the rest. kN > 0: the neuron count is that constant (loops unroll, accumulators stay
// in registers); kN = 0: it is the run-time n.
template <int kN>
[[gnu::always_inline]] inline ForwardSums ForwardKernel(int n_runtime, const double* __restrict w1,
                                                        const double* __restrict w2, const double* __restrict p,
                                                        double x0, double x1, bool bias, double* __restrict tau,
                                                        double* __restrict g) {
  const int n = kN > 0 ? kN : n_runtime;
  const int blocks = n / kLanes, vector_end = blocks * kLanes;
  const double* w1x = w1;  // W1 is column-major n × p: the x, ẋ and bias columns
  const double* w1v = w1 + n;
  const double* w1b = w1 + 2 * n;
  const V4 zero{0.0, 0.0, 0.0, 0.0};
  V4 force = zero, dx = zero, dv = zero, dvv = zero;
  // A fixed neuron count: every block's activation first, then their tanh together.
  constexpr int kBlocks = kN / kLanes;
  V4 activation[kBlocks > 0 ? kBlocks : 1];
  if constexpr (kBlocks > 0) {
    for (int k = 0; k < kBlocks; ++k) {
      const int b = k * kLanes;
      activation[k] = Load(w1x + b) * x0 + Load(w1v + b) * x1;
      if (bias) activation[k] += Load(w1b + b);
    }
    TanhBlocks<kBlocks>(activation);  // (8)
  }
  for (int b = 0; b < vector_end; b += kLanes) {
    const V4 wx = Load(w1x + b), wv = Load(w1v + b), wo = Load(w2 + b);
    V4 t;
    if constexpr (kBlocks > 0) {
      t = activation[b / kLanes];
    } else {
      V4 a = wx * x0 + wv * x1;
      if (bias) a += Load(w1b + b);
      t = Tanh4(a);  // (8)
    }
    Store(tau + b, t);
    force += wo * t;                // (9)
    const V4 slope = 1.0 - t * t;  // f'(a_i)
    Store(g + b, slope * wx);      // ∂τ_i/∂x·scale
    const V4 gain = wo * slope;
    dx += gain * wx;
    const V4 gain_v = gain * wv;
    dv += gain_v;
    dvv += gain_v * (t * wv);  // f''(a) = −2 τ f'(a)
  }
  ForwardSums sums{Sum(force), Sum(dx), Sum(dv), 0.0, Sum(dvv)};
  if (vector_end < n) {  // the last n mod 4 neurons, through the same tanh
    V4 a = zero;
    for (int i = vector_end; i < n; ++i) {
      a[i - vector_end] = w1x[i] * x0 + w1v[i] * x1;
      if (bias) a[i - vector_end] += w1b[i];
    }
    const V4 t = Tanh4(a);
    for (int i = vector_end; i < n; ++i) {
      tau[i] = t[i - vector_end];
      sums.force += w2[i] * tau[i];
      const double slope = 1.0 - tau[i] * tau[i];
      g[i] = slope * w1x[i];
      const double gain = w2[i] * slope;
      sums.dx += gain * w1x[i];
      const double gain_v = gain * w1v[i];
      sums.dv += gain_v;
      sums.dvv += gain_v * (tau[i] * w1v[i]);
    }
  }
  if (p != nullptr) {
    // gᵀPg = Σ_i g_i (P g)_i, P g over the columns of P (all i at once, in order of j).
    V4 pg[kMaxNeurons / kLanes];
    double pg_rest[kLanes];
    for (int b = 0; b < blocks; ++b) pg[b] = zero;
    for (int i = vector_end; i < n; ++i) pg_rest[i - vector_end] = 0.0;
    for (int j = 0; j < n; ++j) {
      const double gj = g[j];
      const double* column = p + static_cast<std::ptrdiff_t>(j) * n;
      for (int b = 0; b < blocks; ++b) pg[b] += Load(column + b * kLanes) * gj;
      for (int i = vector_end; i < n; ++i) pg_rest[i - vector_end] += column[i] * gj;
    }
    V4 quadratic = zero;
    for (int b = 0; b < blocks; ++b) quadratic += Load(g + b * kLanes) * pg[b];
    sums.gpg = Sum(quadratic);
    for (int i = vector_end; i < n; ++i) sums.gpg += g[i] * pg_rest[i - vector_end];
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

template <int kN>
[[gnu::always_inline]] inline void UpdateKernel(int n_runtime, double* __restrict columns, const double* __restrict a,
                                                const double* __restrict b, double f) {
  const int n = kN > 0 ? kN : n_runtime;
  const int blocks = n / kLanes, vector_end = blocks * kLanes;
  for (int j = 0; j < n; ++j) {  // column j: P_ij for all i
    double* column = columns + static_cast<std::ptrdiff_t>(j) * n;
    const double bj = b[j];
    for (int k = 0; k < blocks; ++k) {
      double* run = column + k * kLanes;
      Store(run, (Load(run) - Load(a + k * kLanes) * bj) * f);
    }
    for (int i = vector_end; i < n; ++i) column[i] = (column[i] - a[i] * bj) * f;
  }
}

template <int kN>
[[gnu::always_inline]] inline ForwardSums Forward(const SmnnState& s, int n, bool bias, bool information,
                                                  SmnnEval& e) {
  return ForwardKernel<kN>(n, s.w1.data(), s.w2.data(), information ? s.metric.data() : nullptr, e.input(0),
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
    double* p = s.metric.data();                                                                            \
    n == kTableNeurons ? UpdateKernel<kTableNeurons>(n, p, a, b, f) : UpdateKernel<0>(n, p, a, b, f);       \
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
  if (isa != SmnnIsa::kBaseline && __builtin_cpu_supports("avx2")) return kAvx2Kernels;  // kAvx2 falls back
#else
  (void)isa;
#endif
  return kBaselineKernels;
}

}  // namespace haptics::detail
