// Pearson correlation (Eq. 15) and the joint correlation of one axis with the
// matching axes of the other sensors (Eq. 14, and its n-sensor form).
#pragma once

#include <cmath>
#include <limits>

namespace skewmag::fusion {

// |r| closer to 1 than this is ±1 up to rounding. Snapping makes the exactly
// degenerate windows (λ = 2 always gives r = ±1) give exact, reproducible
// weights instead of ratios of rounding residues.
template <typename S>
constexpr S pearson_snap() {
  return S(64) * std::numeric_limits<S>::epsilon();
}

// Eq. 15 from centred co-moments; 0 when either series is flat (undefined),
// snapped to ±1 within pearson_snap and so kept inside [-1, 1].
template <typename S>
S pearson(S cxy, S cxx, S cyy, bool flat) {
  if (flat) return S(0);
  const S denom = std::sqrt(cxx * cyy);
  if (!(denom > S(0))) return S(0);
  const S r = cxy / denom;
  if (r > S(1) - pearson_snap<S>()) return S(1);
  if (r < pearson_snap<S>() - S(1)) return S(-1);
  return r;
}

// The same from cxy and the inverse standard deviations 1/√cxx, 1/√cyy
// (both > 0 unless flat), as the engine computes them once per sensor.
template <typename S>
S pearson_scaled(S cxy, S inv_sd_x, S inv_sd_y, bool flat) {
  if (flat) return S(0);
  const S r = cxy * inv_sd_x * inv_sd_y;
  if (!(r == r)) return S(0);
  if (r > S(1) - pearson_snap<S>()) return S(1);
  if (r < pearson_snap<S>() - S(1)) return S(-1);
  return r;
}

// Eq. 14 for exactly two other sensors a, b:
//   ρ² = (r_ηa² + r_ηb² ∓ 2·r_ηa·r_ηb·r_ab) / (1 - r_ab² + ε).
// textbook (the multiple-correlation coefficient) uses '-', printed uses '+'.
// Both numerators are >= (|r_ηa| - |r_ηb|)² >= 0, so the root is real.
//
// When the three series are nearly collinear, numerator and denominator both
// vanish and the textbook numerator becomes a difference of its terms; a
// numerator below joint_numerator_snap · (r_ηa² + r_ηb²) is that cancellation's
// rounding, not evidence, and is taken as 0 (else ε would turn a rounding
// residue into a large ρ). Relative to the terms, not absolute: an absolute
// 1024 ulp is 1.2e-4 in float and zeroed every ρ below ~0.011 in float only,
// so that float and double weighted quiet axes differently. At |r| ≈ 1 the
// threshold is 1024 ulp as before.
template <typename S>
constexpr S joint_numerator_snap() {
  return S(512) * std::numeric_limits<S>::epsilon();
}

template <typename S>
S joint_correlation_pair(S r_ea, S r_eb, S r_ab, S epsilon, bool printed) {
  const S cross = S(2) * r_ea * r_eb * r_ab;
  const S terms = r_ea * r_ea + r_eb * r_eb;
  const S num = terms + (printed ? cross : -cross);
  if (!(num > joint_numerator_snap<S>() * terms)) return S(0);
  const S den = (S(1) - r_ab * r_ab) + epsilon;
  return std::sqrt(num / den);
}

// n-sensor form: ρ² = rᵀ (R + εI)⁻¹ r, r the correlations of η with the m
// other sensors, R their m×m correlation matrix (unit diagonal). For m = 2 we
// use joint_correlation_pair instead (the paper's formula). Cholesky on a
// fixed-size array: R + εI is positive definite for ε > 0 when R is a
// correlation matrix of one window; should rounding break that, the pivot
// guard returns the best bound we have, max |r_i|.
template <typename S, int M>
S joint_correlation_ridge(const S (&r)[M], const S (&R)[M][M], int m, S epsilon) {
  // Row-by-row (Cholesky-Banachiewicz) with 1/L_jj kept: one square root and
  // one division per pivot; the rest are products, off the latency chain.
  S L[M][M];
  S inv_diag[M];
  S y[M];
  S maxabs = S(0);
  if (m > M) m = M;  // never; tells the optimiser the loops stay inside the arrays
  for (int i = 0; i < m; ++i) maxabs = std::fabs(r[i]) > maxabs ? std::fabs(r[i]) : maxabs;
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < i; ++j) {
      S s = R[i][j];
      for (int k = 0; k < j; ++k) s -= L[i][k] * L[j][k];
      L[i][j] = s * inv_diag[j];
    }
    S d = R[i][i] + epsilon;
    for (int k = 0; k < i; ++k) d -= L[i][k] * L[i][k];
    if (!(d > S(0))) return maxabs;
    const S l = std::sqrt(d);
    L[i][i] = l;
    inv_diag[i] = S(1) / l;
  }
  // ρ² = |L⁻¹ r|²
  S q = S(0);
  for (int i = 0; i < m; ++i) {
    S s = r[i];
    for (int k = 0; k < i; ++k) s -= L[i][k] * y[k];
    y[i] = s * inv_diag[i];
    q += y[i] * y[i];
  }
  return std::sqrt(q);
}

// The n-sensor form for every sensor of one axis at once. With A = R + εI
// over all m sensors and P = A⁻¹, the Schur complement of sensor k gives
//     1/P_kk = A_kk - r_kᵀ (A_{-k})⁻¹ r_k = (1 + ε) - ρ_k²,
// so one Cholesky factorisation and the diagonal of A⁻¹ replace m
// factorisations of the (m-1)×(m-1) matrices. Returns false (and the caller
// uses joint_correlation_ridge per sensor) when A is not numerically positive
// definite.
template <typename S, int M>
bool joint_correlation_all(const S (&R)[M][M], int m, S epsilon, S (&rho)[M]) {
  if (m > M) m = M;  // never; as above
  S L[M][M];
  S inv_diag[M];
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < i; ++j) {
      S s = R[i][j];
      for (int k = 0; k < j; ++k) s -= L[i][k] * L[j][k];
      L[i][j] = s * inv_diag[j];
    }
    S d = S(1) + epsilon;
    for (int k = 0; k < i; ++k) d -= L[i][k] * L[i][k];
    if (!(d > S(0))) return false;
    const S l = std::sqrt(d);
    L[i][i] = l;
    inv_diag[i] = S(1) / l;
  }
  // W = L⁻¹ column by column; P_kk = Σ_i W_ik².
  for (int j = 0; j < m; ++j) {
    S w[M];
    w[j] = inv_diag[j];
    S p = w[j] * w[j];
    for (int i = j + 1; i < m; ++i) {
      S s = S(0);
      for (int k = j; k < i; ++k) s -= L[i][k] * w[k];
      w[i] = s * inv_diag[i];
      p += w[i] * w[i];
    }
    const S rho2 = (S(1) + epsilon) - S(1) / p;
    rho[j] = rho2 > S(0) ? std::sqrt(rho2) : S(0);
  }
  return true;
}

}  // namespace skewmag::fusion
