// The SMNN's per-sample arithmetic over contiguous storage (internal to smnn.cpp).
//
//   Forward   (8), (9), the sums of (30) and gᵀPg in one pass over W1, W2 and P
//   Times     P·T_H
//   Update    P ← (P − a bᵀ)·f (rank one; f = 1 is exact)
//
// Neurons go four at a time in vectors (the last n mod 4 one at a time), tanh is the
// four-lane Tanh4 in smnn_kernel.cpp (within 2.6 units in the last place of the exact
// value; std::tanh is within 1.9). Each kernel is compiled for n = 12 (Table I) with its
// loops unrolled and for any n up to kMaxNeurons, and each of those for baseline x86-64
// and for AVX2; the Smnn picks one set when it is built.
//
// Reassociation: the sums over neurons in (9), (30) and gᵀPg are taken in four lanes,
// each lane in order of i, the lanes then added as (l0 + l1) + (l2 + l3); gᵀPg is
// Σ_i g_i (Pg)_i (P's columns) where a plain loop might take Σ_j (gᵀP)_j g_j. The results
// differ from sequential sums by rounding only (at most about n·ε·Σ|terms|; tests:
// SmnnKernelTest.ForwardPassMatchesAStraightforwardImplementation). The order is fixed
// in the code, not left to the compiler, and FMA is not enabled, so every instruction
// set gives bit-identical results (SmnnKernelTest.InstructionSetPathsAreBitIdentical).
#pragma once

#include "haptics/smnn.h"

namespace haptics::detail {

struct ForwardSums {
  double force = 0.0;  //!< Σ w2_i τ_i
  double dx = 0.0;     //!< Σ w2_i f'(a_i) w1_i,x
  double dv = 0.0;     //!< Σ w2_i f'(a_i) w1_i,v
  double gpg = 0.0;    //!< gᵀPg with g_i = f'(a_i) w1_i,x (information metric only)
  double dvv = 0.0;    //!< Σ w2_i f'(a_i) τ_i w1_i,v²: ∂²NNF/∂X_v² = −2·dvv
};

struct SmnnKernels {
  //! Fills e.hidden and e.slope_x (already sized n) from e.input and returns the sums.
  ForwardSums (*forward)(const SmnnState& s, int n, bool bias, bool information, SmnnEval& e);
  //! out = P h (column-major P, sequential over the columns).
  void (*times)(const SmnnState& s, int n, const double* h, double* out);
  //! P_ij ← (P_ij − a_i b_j)·f on s.metric.
  void (*update)(SmnnState& s, int n, const double* a, const double* b, double f);
};

//! The kernels for `isa` (kAuto: AVX2 when the CPU has it).
const SmnnKernels& SelectSmnnKernels(SmnnIsa isa);

}  // namespace haptics::detail
