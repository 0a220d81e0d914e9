/* Second derivatives of the per-element geometry of element_geometry.h: edge lengths,
 * triangle areas and signed dihedral angles. Shared by the OpenCL kernels and the C++ CPU path.
 * Matrices are row-major arrays; a Hessian over m vertices is (3m) x (3m), entry
 * (3p + a, 3q + b) = d^2 f / (dx_p[a] dx_q[b]). Derivations: docs/method-choices.md,
 * "Dihedral-angle Hessian". */
#ifndef SHELLSPLINE_ELEMENT_HESSIANS_H
#define SHELLSPLINE_ELEMENT_HESSIANS_H

#include "element_geometry.h"

/* m = [v]_x, the matrix of the cross product v x . (row-major 3x3). */
SS_FN void ss_cross_matrix(double3 v, double* m) {
  m[0] = 0.0;
  m[1] = -v.z;
  m[2] = v.y;
  m[3] = v.z;
  m[4] = 0.0;
  m[5] = -v.x;
  m[6] = -v.y;
  m[7] = v.x;
  m[8] = 0.0;
}

/* c = a b for 3x3 matrices. */
SS_FN void ss_mat3_mul(const double* a, const double* b, double* c) {
  for (int r = 0; r < 3; ++r)
    for (int s = 0; s < 3; ++s)
      c[3 * r + s] = a[3 * r] * b[s] + a[3 * r + 1] * b[3 + s] + a[3 * r + 2] * b[6 + s];
}

/* Adds `scale` times the 3x3 matrix m into block (p, q) of the n-column matrix h. */
SS_FN void ss_add_block(double* h, int n, int p, int q, double scale, const double* m) {
  for (int r = 0; r < 3; ++r)
    for (int s = 0; s < 3; ++s) h[(3 * p + r) * n + 3 * q + s] += scale * m[3 * r + s];
}

/* Adds `scale` times the outer product u v^T into block (p, q) of the n-column matrix h. */
SS_FN void ss_add_outer_block(double* h, int n, int p, int q, double scale, double3 u, double3 v) {
  const double uu[3] = {u.x, u.y, u.z};
  const double vv[3] = {v.x, v.y, v.z};
  for (int r = 0; r < 3; ++r)
    for (int s = 0; s < 3; ++s) h[(3 * p + r) * n + 3 * q + s] += scale * uu[r] * vv[s];
}

/* Hessian of the edge length |b - a|: the 3x3 block d^2 l / da^2 = d^2 l / db^2 =
 * (I - u u^T) / l with u the unit edge; the mixed blocks are its negative. */
SS_FN void ss_edge_length_hessian_block(double3 a, double3 b, double* block) {
  const double3 d = b - a;
  const double l = length(d);
  const double3 u = d / l;
  const double uu[3] = {u.x, u.y, u.z};
  for (int r = 0; r < 3; ++r)
    for (int s = 0; s < 3; ++s) block[3 * r + s] = ((r == s ? 1.0 : 0.0) - uu[r] * uu[s]) / l;
}

/* Hessian (9x9) of the area of the triangle (a, b, c). With n = (b - a) x (c - a) and
 * M_p = dn/dx_p (M_a = [c - b]_x, M_b = [a - c]_x, M_c = [b - a]_x), the area gradient is
 * M_p^T n / (2|n|), and
 *   H_pq = -M_p (I - n^ n^^T) M_q / (2|n|) + s_pq [n^]_x / 2
 * where s_pq = +1 for (a,c), (b,a), (c,b), -1 for (a,b), (b,c), (c,a), 0 on the diagonal. */
SS_FN void ss_triangle_area_hessian(double3 a, double3 b, double3 c, double* h) {
  const double3 n = cross(b - a, c - a);
  const double n_length = length(n);
  const double3 unit = n / n_length;
  double m[3][9];
  ss_cross_matrix(c - b, m[0]);
  ss_cross_matrix(a - c, m[1]);
  ss_cross_matrix(b - a, m[2]);
  double projector[9];
  const double nn[3] = {unit.x, unit.y, unit.z};
  for (int r = 0; r < 3; ++r)
    for (int s = 0; s < 3; ++s) projector[3 * r + s] = (r == s ? 1.0 : 0.0) - nn[r] * nn[s];
  double unit_cross[9];
  ss_cross_matrix(unit, unit_cross);
  for (int i = 0; i < 81; ++i) h[i] = 0.0;
  for (int p = 0; p < 3; ++p) {
    double mp_projector[9];
    ss_mat3_mul(m[p], projector, mp_projector);
    for (int q = 0; q < 3; ++q) {
      double block[9];
      ss_mat3_mul(mp_projector, m[q], block);
      ss_add_block(h, 9, p, q, -0.5 / n_length, block);
      if (q == (p + 2) % 3) ss_add_block(h, 9, p, q, 0.5, unit_cross);
      if (q == (p + 1) % 3) ss_add_block(h, 9, p, q, -0.5, unit_cross);
    }
  }
}

/* Jacobian blocks of w = -|e| n / |n|^2 (the gradient of the angle at a wing vertex) with
 * respect to one vertex: J = sign_e * (n / |n|^2) e^^T - |e| P dn/dx, where
 * P = (I - 2 n^ n^^T) / |n|^2 and dn/dx = `dn` (a 3x3 matrix); sign_e is +1 for x_i, -1 for x_j
 * and 0 for the wing vertex itself (d|e|/dx_i = -e^, d|e|/dx_j = e^). */
SS_FN void ss_wing_gradient_jacobian(double3 n, double3 e_unit, double e_length, double sign_e,
                                     const double* dn, double* jacobian) {
  const double n_sq = dot(n, n);
  const double nn[3] = {n.x, n.y, n.z};
  const double ee[3] = {e_unit.x, e_unit.y, e_unit.z};
  double projector[9];
  for (int r = 0; r < 3; ++r)
    for (int s = 0; s < 3; ++s)
      projector[3 * r + s] = ((r == s ? 1.0 : 0.0) - 2.0 * nn[r] * nn[s] / n_sq) / n_sq;
  double product[9];
  ss_mat3_mul(projector, dn, product);
  for (int r = 0; r < 3; ++r)
    for (int s = 0; s < 3; ++s)
      jacobian[3 * r + s] = sign_e * nn[r] * ee[s] / n_sq - e_length * product[3 * r + s];
}

/* Hessian (12x12, vertex order i, j, k, l) of ss_dihedral_angle, by differentiating
 * ss_dihedral_angle_gradient: with w_k = -|e| n1/|n1|^2, w_l = -|e| n2/|n2|^2 and the edge
 * parameters t_k, t_l of the wing vertices' projections onto the edge,
 *   g_k = w_k, g_l = w_l, g_i = -(1 - t_k) w_k - (1 - t_l) w_l, g_j = -t_k w_k - t_l w_l,
 * so d g_i = -(1 - t_k) dw_k + w_k dt_k^T - (1 - t_l) dw_l + w_l dt_l^T, and likewise for j.
 * The result is symmetrised, which only removes rounding differences. */
SS_FN void ss_dihedral_angle_hessian(double3 xi, double3 xj, double3 xk, double3 xl, double* h) {
  const double3 e = xj - xi;
  const double e_sq = dot(e, e);
  const double e_length = sqrt(e_sq);
  const double3 e_unit = e / e_length;
  const double3 ak = xk - xi;
  const double3 al = xl - xi;
  const double3 n1 = cross(e, ak);
  const double3 n2 = cross(al, e);
  const double3 wk = (-e_length / dot(n1, n1)) * n1;
  const double3 wl = (-e_length / dot(n2, n2)) * n2;
  const double tk = dot(ak, e) / e_sq;
  const double tl = dot(al, e) / e_sq;

  /* dn1/dx_i = [xk - xj]_x, dn1/dx_j = -[ak]_x, dn1/dx_k = [e]_x;
   * dn2/dx_i = [xj - xl]_x, dn2/dx_j = [al]_x, dn2/dx_l = -[e]_x. */
  double dn[9];
  double jk[4][9];
  double jl[4][9];
  ss_cross_matrix(xk - xj, dn);
  ss_wing_gradient_jacobian(n1, e_unit, e_length, 1.0, dn, jk[0]);
  ss_cross_matrix(-ak, dn);
  ss_wing_gradient_jacobian(n1, e_unit, e_length, -1.0, dn, jk[1]);
  ss_cross_matrix(e, dn);
  ss_wing_gradient_jacobian(n1, e_unit, e_length, 0.0, dn, jk[2]);
  ss_cross_matrix(xj - xl, dn);
  ss_wing_gradient_jacobian(n2, e_unit, e_length, 1.0, dn, jl[0]);
  ss_cross_matrix(al, dn);
  ss_wing_gradient_jacobian(n2, e_unit, e_length, -1.0, dn, jl[1]);
  ss_cross_matrix(-e, dn);
  ss_wing_gradient_jacobian(n2, e_unit, e_length, 0.0, dn, jl[3]);
  for (int r = 0; r < 9; ++r) {
    jk[3][r] = 0.0;
    jl[2][r] = 0.0;
  }

  /* Gradients of t_k and t_l with respect to x_i, x_j, and the wing vertex. */
  double3 dtk[4];
  double3 dtl[4];
  dtk[0] = (-1.0 / e_sq) * (e + ak - (2.0 * tk) * e);
  dtk[1] = (1.0 / e_sq) * (ak - (2.0 * tk) * e);
  dtk[2] = (1.0 / e_sq) * e;
  dtk[3] = make_double3(0.0, 0.0, 0.0);
  dtl[0] = (-1.0 / e_sq) * (e + al - (2.0 * tl) * e);
  dtl[1] = (1.0 / e_sq) * (al - (2.0 * tl) * e);
  dtl[2] = make_double3(0.0, 0.0, 0.0);
  dtl[3] = (1.0 / e_sq) * e;

  for (int r = 0; r < 144; ++r) h[r] = 0.0;
  for (int q = 0; q < 4; ++q) {
    ss_add_block(h, 12, 2, q, 1.0, jk[q]);
    ss_add_block(h, 12, 3, q, 1.0, jl[q]);
    ss_add_block(h, 12, 0, q, -(1.0 - tk), jk[q]);
    ss_add_block(h, 12, 0, q, -(1.0 - tl), jl[q]);
    ss_add_outer_block(h, 12, 0, q, 1.0, wk, dtk[q]);
    ss_add_outer_block(h, 12, 0, q, 1.0, wl, dtl[q]);
    ss_add_block(h, 12, 1, q, -tk, jk[q]);
    ss_add_block(h, 12, 1, q, -tl, jl[q]);
    ss_add_outer_block(h, 12, 1, q, -1.0, wk, dtk[q]);
    ss_add_outer_block(h, 12, 1, q, -1.0, wl, dtl[q]);
  }
  for (int r = 0; r < 12; ++r)
    for (int s = 0; s < r; ++s) {
      const double mean = 0.5 * (h[12 * r + s] + h[12 * s + r]);
      h[12 * r + s] = mean;
      h[12 * s + r] = mean;
    }
}

#endif
