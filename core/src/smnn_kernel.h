// The SMNN's per-sample arithmetic over contiguous storage (internal to smnn.cpp).
//
//   Forward   (8), (9), the sums of (30) and gᵀPg in one pass over W1, W2 and the
//             row-major copy of P
//   Times     P·T_H over the column-major P
//   Update    P ← (P − a bᵀ)·f on both copies of P (rank one; f = 1 is exact)
//
// Each kernel is compiled for n = 12 (Table I) with its loops unrolled, and for any n up
// to kMaxNeurons, and each of those for baseline x86-64 and for AVX2; the Smnn picks one
// set when it is built. Every path performs the same IEEE operations in the same order
// as the plain loops they replaced: elementwise work is vectorized, reductions stay
// sequential, and FMA is not enabled (no contraction), so every path gives bit-identical
// results.
#pragma once

#include "haptics/smnn.h"

namespace haptics::detail {

struct ForwardSums {
  double force = 0.0;  //!< Σ w2_i τ_i
  double dx = 0.0;     //!< Σ w2_i f'(a_i) w1_i,x
  double dv = 0.0;     //!< Σ w2_i f'(a_i) w1_i,v
  double gpg = 0.0;    //!< gᵀPg with g_i = f'(a_i) w1_i,x (information metric only)
};

struct SmnnKernels {
  //! Fills e.hidden and e.slope_x (already sized n) from e.input and returns the sums.
  ForwardSums (*forward)(const SmnnState& s, int n, bool bias, bool information, SmnnEval& e);
  //! out = P h (column-major P, sequential over the columns).
  void (*times)(const SmnnState& s, int n, const double* h, double* out);
  //! P_ij ← (P_ij − a_i b_j)·f on s.metric and s.metric_rows alike.
  void (*update)(SmnnState& s, int n, const double* a, const double* b, double f);
};

//! The kernels for `isa` (kAuto: AVX2 when the CPU has it).
const SmnnKernels& SelectSmnnKernels(SmnnIsa isa);

}  // namespace haptics::detail
