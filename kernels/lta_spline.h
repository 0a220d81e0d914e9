/* The LThetaA spline system of one descriptor (paper, eq. 11; derivation in
 * docs/method-choices.md, "LThetaA spline systems"), for OpenCL C and C++.
 *
 * One descriptor (an edge length, a dihedral angle or a triangle area) has a value z_k and a
 * reference weight w_k > 0 on every grid frame k = 0..n-1. Its spline minimises
 *     sum_r w_r (z_r - a_r z_{r-1} - b_r z_{r+1})^2,   a_r = w_{r-1} / (w_{r-1} + w_r),
 *                                                      b_r = w_r / (w_{r-1} + w_r),
 * over rows r = 1..n-2 (natural, Hermite) or r = 0..n-1 with indices mod n (periodic), with
 * the keyframe values fixed. The normal matrix M = D^T W D is pentadiagonal; periodic rows add
 * corner entries, which a bordered solve takes care of: the last nb = min(2, n) unknowns form
 * the border, the first ni = n - nb a pentadiagonal block factorized as L D L^T.
 *
 * Layout (batched over `count` descriptors): value of descriptor d at frame k at
 * [k * count + d]; scratch holds 6 arrays of n per descriptor at [(m * n + k) * count + d]:
 * m = 0, 1, 2 the band (M(k,k), M(k,k+1), M(k,k+2)), 3 the right-hand side and solution,
 * 4, 5 the border columns M(k, ni), M(k, ni + 1). */
#ifndef SHELLSPLINE_LTA_SPLINE_H
#define SHELLSPLINE_LTA_SPLINE_H

#include "element_common.h"

/* Scratch slot of entry (i, j), i <= j, of the normal matrix. */
SS_FN ulong ss_spline_slot(uint i, uint j, uint n, uint ni, uint d, uint count) {
  const uint m = j >= ni ? 4 + (j - ni) : j - i;
  return ((ulong)m * n + i) * count + d;
}

/* The o-th neighbour (o = -2..2) of frame i on the grid, or SS_NO_INDEX when it is off a
 * non-periodic grid or repeats an earlier neighbour (a periodic grid shorter than 5). */
SS_FN uint ss_spline_neighbour(uint i, int o, uint n, uint periodic) {
  uint candidates[5];
  for (int p = -2; p <= o; ++p) {
    const int shifted = (int)i + p;
    uint j = SS_NO_INDEX;
    if (periodic)
      j = (uint)((shifted % (int)n + (int)n) % (int)n);
    else if (shifted >= 0 && shifted < (int)n)
      j = (uint)shifted;
    for (int q = -2; q < p && j != SS_NO_INDEX; ++q)
      if (candidates[q + 2] == j) j = SS_NO_INDEX;
    candidates[p + 2] = j;
  }
  return candidates[o + 2];
}

/* Solves the spline system of descriptor d. is_key[k] != 0 marks frames whose value is given
 * in `values`; the other frames' values are overwritten with the solution. */
SS_ENTRY_FN void ss_lta_spline_solve(uint d, uint count, uint n, uint periodic,
                               SS_GLOBAL const uint* is_key, SS_GLOBAL const double* weights,
                               SS_GLOBAL double* values, SS_GLOBAL double* scratch) {
  const uint nb = periodic ? (n < 2 ? n : 2) : 0;
  const uint ni = n - nb;

  // Step 1: clear the scratch and assemble M = sum_r w_r d_r d_r^T (each stored entry i <= j
  // takes the ordered pairs that land on it; aliased indices on short periodic grids add up).
  for (uint m = 0; m < 6; ++m)
    for (uint k = 0; k < n; ++k) scratch[((ulong)m * n + k) * count + d] = 0.0;
  const uint first_row = periodic ? 0 : 1;
  const uint end_row = periodic ? n : (n >= 2 ? n - 1 : 0);
  for (uint r = first_row; r < end_row; ++r) {
    const uint previous = r == 0 ? n - 1 : r - 1;
    const uint next = r + 1 == n ? 0 : r + 1;
    const double w_previous = weights[(ulong)previous * count + d];
    const double w_row = weights[(ulong)r * count + d];
    const uint index[3] = {previous, r, next};
    const double row[3] = {-w_previous / (w_previous + w_row), 1.0, -w_row / (w_previous + w_row)};
    for (uint a = 0; a < 3; ++a)
      for (uint b = 0; b < 3; ++b)
        if (index[a] <= index[b])
          scratch[ss_spline_slot(index[a], index[b], n, ni, d, count)] += w_row * row[a] * row[b];
  }

  // Step 2: move the keyframe values to the right-hand side; keyframe rows become identity.
  for (uint i = 0; i < n; ++i) {
    const ulong rhs_slot = ((ulong)3 * n + i) * count + d;
    if (is_key[i]) {
      scratch[rhs_slot] = values[(ulong)i * count + d];
      continue;
    }
    double rhs = 0.0;
    for (int o = -2; o <= 2; ++o) {
      const uint j = ss_spline_neighbour(i, o, n, periodic);
      if (j == SS_NO_INDEX || !is_key[j]) continue;
      const ulong slot =
          i < j ? ss_spline_slot(i, j, n, ni, d, count) : ss_spline_slot(j, i, n, ni, d, count);
      rhs -= scratch[slot] * values[(ulong)j * count + d];
    }
    scratch[rhs_slot] = rhs;
  }
  for (uint i = 0; i < n; ++i) {
    if (!is_key[i]) continue;
    for (int o = -2; o <= 2; ++o) {
      const uint j = ss_spline_neighbour(i, o, n, periodic);
      if (j == SS_NO_INDEX) continue;
      const ulong slot =
          i <= j ? ss_spline_slot(i, j, n, ni, d, count) : ss_spline_slot(j, i, n, ni, d, count);
      scratch[slot] = i == j ? 1.0 : 0.0;
    }
  }

  // Step 3: L D L^T of the pentadiagonal block (unit lower L overwrites the off-diagonals).
#define SS_BAND(m, k) scratch[((ulong)(m)*n + (k)) * count + d]
  for (uint j = 0; j < ni; ++j) {
    double diagonal = SS_BAND(0, j);
    if (j >= 1) diagonal -= SS_BAND(1, j - 1) * SS_BAND(1, j - 1) * SS_BAND(0, j - 1);
    if (j >= 2) diagonal -= SS_BAND(2, j - 2) * SS_BAND(2, j - 2) * SS_BAND(0, j - 2);
    SS_BAND(0, j) = diagonal;
    if (j + 1 < ni) {
      double coupling = SS_BAND(1, j);
      if (j >= 1) coupling -= SS_BAND(2, j - 1) * SS_BAND(1, j - 1) * SS_BAND(0, j - 1);
      SS_BAND(1, j) = coupling / diagonal;
    }
    if (j + 2 < ni) SS_BAND(2, j) = SS_BAND(2, j) / diagonal;
  }

  // Step 4: forward substitution (L^{-1}) of the right-hand side and the border columns.
  for (uint m = 3; m < 4 + nb; ++m)
    for (uint j = 1; j < ni; ++j) {
      double v = SS_BAND(m, j) - SS_BAND(1, j - 1) * SS_BAND(m, j - 1);
      if (j >= 2) v -= SS_BAND(2, j - 2) * SS_BAND(m, j - 2);
      SS_BAND(m, j) = v;
    }

  // Step 5: the border unknowns from the Schur complement S = C - U^T D^{-1} U.
  double x_border[2] = {0.0, 0.0};
  if (nb > 0) {
    double s[2][2];
    double t[2];
    for (uint a = 0; a < nb; ++a) {
      t[a] = SS_BAND(3, ni + a);
      for (uint i = 0; i < ni; ++i) t[a] -= SS_BAND(4 + a, i) * SS_BAND(3, i) / SS_BAND(0, i);
      for (uint b = a; b < nb; ++b) {
        double v = SS_BAND(4 + b, ni + a);
        for (uint i = 0; i < ni; ++i) v -= SS_BAND(4 + a, i) * SS_BAND(4 + b, i) / SS_BAND(0, i);
        s[a][b] = v;
        s[b][a] = v;
      }
    }
    if (nb == 1) {
      x_border[0] = t[0] / s[0][0];
    } else {
      const double l10 = s[1][0] / s[0][0];
      x_border[1] = (t[1] - l10 * t[0]) / (s[1][1] - l10 * s[0][1]);
      x_border[0] = (t[0] - s[0][1] * x_border[1]) / s[0][0];
    }
  }

  // Step 6: the block unknowns: diagonal scaling, then back substitution (L^{-T}).
  for (uint i = 0; i < ni; ++i) {
    double v = SS_BAND(3, i);
    for (uint a = 0; a < nb; ++a) v -= SS_BAND(4 + a, i) * x_border[a];
    SS_BAND(3, i) = v / SS_BAND(0, i);
  }
  for (uint step = 0; step < ni; ++step) {
    const uint j = ni - 1 - step;
    double v = SS_BAND(3, j);
    if (j + 1 < ni) v -= SS_BAND(1, j) * SS_BAND(3, j + 1);
    if (j + 2 < ni) v -= SS_BAND(2, j) * SS_BAND(3, j + 2);
    SS_BAND(3, j) = v;
  }
  for (uint a = 0; a < nb; ++a) SS_BAND(3, ni + a) = x_border[a];

  // Step 7: the free frames take the solution; keyframes keep their values.
  for (uint k = 0; k < n; ++k)
    if (!is_key[k]) values[(ulong)k * count + d] = SS_BAND(3, k);
#undef SS_BAND
}

#endif
