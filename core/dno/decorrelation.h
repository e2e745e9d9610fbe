// The multi-scale noise decorrelation regulariser of DNO (spec 9.2, StyleGAN2's noise regulariser):
// for one sample z [L, C] along its first (time) axis, pad L up to a power of two with fresh
// standard normals (constants, no gradient), then, while the length is > 2 ... down to 2:
//   term = (mean over time and channels of z[t, c] * z[t - 1, c])^2   (t - 1 circular),
//   and average-pool pairs of time steps (length halves).
// R = the sum of the terms: 7 of them for 100 frames (128, 64, ..., 2). White noise gives R ≈ 0; a
// z whose neighbouring frames agree (a smooth, low-frequency z) is penalised.
#pragma once

#include "nn/rng.h"
#include "nn/tensor.h"

namespace hoidini::dno {

using nn::CView;
using nn::View;

// Returns R(z) for z [L, C] (L >= 2) and adds scale * dR/dz to grad [L, C] when grad is not empty.
// The padding is drawn from pad_rng in row-major (time, channel) order.
template <class T>
double decorrelation(CView<T> z, nn::Rng& pad_rng, View<T> grad = {}, double scale = 1.0);

}  // namespace hoidini::dno
