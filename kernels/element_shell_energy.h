/* Element terms of the discrete-shells energy W[s, t] (paper eq. 9) with all weights taken
 * from the first argument s:
 *   edge e:  mu d_e (l_e - l~_e)^2 / l_e^2 + eta l_e^2 wrap(theta_e - theta~_e)^2 / d_e
 *            (d_e = (a_1 + a_2) / 3; a boundary edge has d_e = a_1 / 3 and no bending term)
 *   face t:  lambda (a_t - a~_t)^2 / a_t
 * Each element gives its value, its gradients in s and t and its three Hessian blocks
 * (ss, tt, st) over its 4 (edge) or 3 (face) vertices, as 12x12 row-major local matrices.
 * The scatter functions add an element's terms into global arrays; callers run them over
 * elements of one colour at a time, so that no two concurrent elements touch the same entry.
 * Shared by the OpenCL kernels (shell_energy.cl) and the C++ CPU path. */
#ifndef SHELLSPLINE_ELEMENT_SHELL_ENERGY_H
#define SHELLSPLINE_ELEMENT_SHELL_ENERGY_H

#include "element_hessians.h"

#define SS_WANT_VALUE 1u
#define SS_WANT_GRADIENT_1 2u
#define SS_WANT_GRADIENT_2 4u
#define SS_WANT_HESSIAN_11 8u
#define SS_WANT_HESSIAN_22 16u
#define SS_WANT_HESSIAN_12 32u
#define SS_WANT_HESSIANS (SS_WANT_HESSIAN_11 | SS_WANT_HESSIAN_22 | SS_WANT_HESSIAN_12)

/* theta - theta~ taken in (-pi, pi]: both angles lie in (-pi, pi], so one turn suffices. */
SS_FN double ss_wrapped_angle_difference(double theta, double theta_t) {
  const double pi = 3.14159265358979323846;
  double difference = theta - theta_t;
  if (difference > pi) difference -= 2.0 * pi;
  if (difference <= -pi) difference += 2.0 * pi;
  return difference;
}

SS_FN void ss_zero(double* values, int count) {
  for (int i = 0; i < count; ++i) values[i] = 0.0;
}

/* Adds the 3-vector v into entries 3 vertex .. 3 vertex + 2 of g. */
SS_FN void ss_put3(double* g, int vertex, double3 v) {
  g[3 * vertex] += v.x;
  g[3 * vertex + 1] += v.y;
  g[3 * vertex + 2] += v.z;
}

/* h += scale * u v^T for 12-vectors (only the first n entries are used). */
SS_FN void ss_add_outer12(double* h, int n, double scale, const double* u, const double* v) {
  if (scale == 0.0) return;
  for (int r = 0; r < n; ++r) {
    const double ur = scale * u[r];
    if (ur == 0.0) continue;
    for (int s = 0; s < n; ++s) h[12 * r + s] += ur * v[s];
  }
}

/* Geometry of one shell at an edge stencil: length, area measure, angle, their gradients
 * (12-vectors over i, j, k, l) and, when wanted, their Hessians (12x12). */
SS_FN void ss_edge_stencil_geometry(const double3* x, int interior, int want_hessians, double* l,
                                    double* d, double* theta, double* gl, double* gd,
                                    double* gtheta, double* hl, double* hd, double* htheta) {
  const double3 xi = x[0], xj = x[1], xk = x[2];
  *l = ss_edge_length(xi, xj);
  double area = ss_triangle_area(xi, xj, xk);
  ss_zero(gl, 12);
  ss_zero(gd, 12);
  ss_zero(gtheta, 12);
  double3 ga, gb, gc, gdd;
  ss_edge_length_gradient(xi, xj, &ga, &gb);
  ss_put3(gl, 0, ga);
  ss_put3(gl, 1, gb);
  ss_triangle_area_gradient(xi, xj, xk, &ga, &gb, &gc);
  ss_put3(gd, 0, ga / 3.0);
  ss_put3(gd, 1, gb / 3.0);
  ss_put3(gd, 2, gc / 3.0);
  if (interior) {
    const double3 xl = x[3];
    area += ss_triangle_area(xj, xi, xl);
    ss_triangle_area_gradient(xj, xi, xl, &ga, &gb, &gc);
    ss_put3(gd, 1, ga / 3.0);
    ss_put3(gd, 0, gb / 3.0);
    ss_put3(gd, 3, gc / 3.0);
    *theta = ss_dihedral_angle(xi, xj, xk, xl);
    ss_dihedral_angle_gradient(xi, xj, xk, xl, &ga, &gb, &gc, &gdd);
    ss_put3(gtheta, 0, ga);
    ss_put3(gtheta, 1, gb);
    ss_put3(gtheta, 2, gc);
    ss_put3(gtheta, 3, gdd);
  } else {
    *theta = 0.0;
  }
  *d = area / 3.0;
  if (!want_hessians) return;

  ss_zero(hl, 144);
  ss_zero(hd, 144);
  double block[9];
  ss_edge_length_hessian_block(xi, xj, block);
  ss_add_block(hl, 12, 0, 0, 1.0, block);
  ss_add_block(hl, 12, 1, 1, 1.0, block);
  ss_add_block(hl, 12, 0, 1, -1.0, block);
  ss_add_block(hl, 12, 1, 0, -1.0, block);
  double ha[81];
  ss_triangle_area_hessian(xi, xj, xk, ha);
  /* local corners of face 1 (i, j, k) are 0, 1, 2; of face 2 (j, i, l) they are 1, 0, 3 */
  for (int p = 0; p < 3; ++p)
    for (int q = 0; q < 3; ++q)
      for (int r = 0; r < 3; ++r)
        for (int s = 0; s < 3; ++s)
          hd[(3 * p + r) * 12 + 3 * q + s] += ha[(3 * p + r) * 9 + 3 * q + s] / 3.0;
  if (interior) {
    const int corner[3] = {1, 0, 3};
    ss_triangle_area_hessian(xj, xi, x[3], ha);
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q)
        for (int r = 0; r < 3; ++r)
          for (int s = 0; s < 3; ++s)
            hd[(3 * corner[p] + r) * 12 + 3 * corner[q] + s] +=
                ha[(3 * p + r) * 9 + 3 * q + s] / 3.0;
    ss_dihedral_angle_hessian(xi, xj, xk, x[3], htheta);
  }
}

/* The edge term of W[s, t] at one stencil: xs, xt hold the stencil's 4 (interior) or 3
 * (boundary) vertices in s and t. Writes the parts selected by `want` (12-vectors and 12x12
 * matrices over i, j, k, l) and returns the value. */
SS_FN double ss_shell_edge_term(const double3* xs, const double3* xt, int interior, double mu,
                                double eta, uint want, double* g1, double* g2, double* h11,
                                double* h22, double* h12) {
  const int hessians = (want & SS_WANT_HESSIANS) != 0;
  const int n = interior ? 12 : 9;
  double l, d, theta, lt, dt, theta_t;
  double gl[12], gd[12], gtheta[12], glt[12], gdt[12], gthetat[12];
  double hl[144], hd[144], htheta[144], hlt[144], hdt[144], hthetat[144];
  ss_edge_stencil_geometry(xs, interior, (want & SS_WANT_HESSIAN_11) != 0, &l, &d, &theta, gl, gd,
                           gtheta, hl, hd, htheta);
  ss_edge_stencil_geometry(xt, interior, (want & SS_WANT_HESSIAN_22) != 0, &lt, &dt, &theta_t, glt,
                           gdt, gthetat, hlt, hdt, hthetat);
  const double eta_e = interior ? eta : 0.0;
  const double q = 1.0 - lt / l;
  const double delta = interior ? ss_wrapped_angle_difference(theta, theta_t) : 0.0;
  const double value = mu * d * q * q + eta_e * l * l * delta * delta / d;

  /* First derivatives in u = (l, d, theta) of s and v = (l~, theta~) of t. */
  const double f_l = 2.0 * mu * d * q * lt / (l * l) + 2.0 * eta_e * l * delta * delta / d;
  const double f_d = mu * q * q - eta_e * l * l * delta * delta / (d * d);
  const double f_theta = 2.0 * eta_e * l * l * delta / d;
  const double f_lt = -2.0 * mu * d * q / l;
  const double f_thetat = -f_theta;
  if (want & SS_WANT_GRADIENT_1)
    for (int r = 0; r < 12; ++r) g1[r] = f_l * gl[r] + f_d * gd[r] + f_theta * gtheta[r];
  if (want & SS_WANT_GRADIENT_2)
    for (int r = 0; r < 12; ++r) g2[r] = f_lt * glt[r] + f_thetat * gthetat[r];
  if (!hessians) return value;

  /* Second derivatives. */
  const double l2 = l * l;
  const double f_ll =
      2.0 * mu * d * lt * (3.0 * lt - 2.0 * l) / (l2 * l2) + 2.0 * eta_e * delta * delta / d;
  const double f_ld = 2.0 * mu * q * lt / l2 - 2.0 * eta_e * l * delta * delta / (d * d);
  const double f_ltheta = 4.0 * eta_e * l * delta / d;
  const double f_dd = 2.0 * eta_e * l2 * delta * delta / (d * d * d);
  const double f_dtheta = -2.0 * eta_e * l2 * delta / (d * d);
  const double f_thetatheta = 2.0 * eta_e * l2 / d;
  const double f_ltlt = 2.0 * mu * d / l2;
  const double f_l_lt = 2.0 * mu * d * (l - 2.0 * lt) / (l2 * l);
  const double f_d_lt = -2.0 * mu * q / l;
  const double f_l_thetat = -f_ltheta;
  const double f_d_thetat = -f_dtheta;
  const double f_theta_thetat = -f_thetatheta;

  if (want & SS_WANT_HESSIAN_11) {
    for (int r = 0; r < 144; ++r)
      h11[r] = f_l * hl[r] + f_d * hd[r] + f_theta * (interior ? htheta[r] : 0.0);
    ss_add_outer12(h11, n, f_ll, gl, gl);
    ss_add_outer12(h11, n, f_ld, gl, gd);
    ss_add_outer12(h11, n, f_ld, gd, gl);
    ss_add_outer12(h11, n, f_ltheta, gl, gtheta);
    ss_add_outer12(h11, n, f_ltheta, gtheta, gl);
    ss_add_outer12(h11, n, f_dd, gd, gd);
    ss_add_outer12(h11, n, f_dtheta, gd, gtheta);
    ss_add_outer12(h11, n, f_dtheta, gtheta, gd);
    ss_add_outer12(h11, n, f_thetatheta, gtheta, gtheta);
  }
  if (want & SS_WANT_HESSIAN_22) {
    for (int r = 0; r < 144; ++r) h22[r] = f_lt * hlt[r] + f_thetat * (interior ? hthetat[r] : 0.0);
    ss_add_outer12(h22, n, f_ltlt, glt, glt);
    ss_add_outer12(h22, n, f_thetatheta, gthetat, gthetat);
  }
  if (want & SS_WANT_HESSIAN_12) {
    ss_zero(h12, 144);
    ss_add_outer12(h12, n, f_l_lt, gl, glt);
    ss_add_outer12(h12, n, f_l_thetat, gl, gthetat);
    ss_add_outer12(h12, n, f_d_lt, gd, glt);
    ss_add_outer12(h12, n, f_d_thetat, gd, gthetat);
    ss_add_outer12(h12, n, f_theta_thetat, gtheta, gthetat);
  }
  return value;
}

/* The face term of W[s, t] on the triangle (xs[0..2]) -> (xt[0..2]); 9-vectors and 9x9 blocks
 * stored in the 12-column layout of the edge terms. */
SS_FN double ss_shell_face_term(const double3* xs, const double3* xt, double lambda, uint want,
                                double* g1, double* g2, double* h11, double* h22, double* h12) {
  const double a = ss_triangle_area(xs[0], xs[1], xs[2]);
  const double at = ss_triangle_area(xt[0], xt[1], xt[2]);
  const double value = lambda * (a - at) * (a - at) / a;
  if (!(want & ~SS_WANT_VALUE)) return value;
  double ga[12], gat[12];
  double3 g0, g1v, g2v;
  ss_zero(ga, 12);
  ss_zero(gat, 12);
  ss_triangle_area_gradient(xs[0], xs[1], xs[2], &g0, &g1v, &g2v);
  ss_put3(ga, 0, g0);
  ss_put3(ga, 1, g1v);
  ss_put3(ga, 2, g2v);
  ss_triangle_area_gradient(xt[0], xt[1], xt[2], &g0, &g1v, &g2v);
  ss_put3(gat, 0, g0);
  ss_put3(gat, 1, g1v);
  ss_put3(gat, 2, g2v);
  const double f_a = lambda * (1.0 - at * at / (a * a));
  const double f_at = -2.0 * lambda * (a - at) / a;
  if (want & SS_WANT_GRADIENT_1)
    for (int r = 0; r < 12; ++r) g1[r] = f_a * ga[r];
  if (want & SS_WANT_GRADIENT_2)
    for (int r = 0; r < 12; ++r) g2[r] = f_at * gat[r];
  double ha[81];
  if (want & SS_WANT_HESSIAN_11) {
    ss_zero(h11, 144);
    ss_triangle_area_hessian(xs[0], xs[1], xs[2], ha);
    for (int r = 0; r < 9; ++r)
      for (int s = 0; s < 9; ++s) h11[12 * r + s] = f_a * ha[9 * r + s];
    ss_add_outer12(h11, 9, 2.0 * lambda * at * at / (a * a * a), ga, ga);
  }
  if (want & SS_WANT_HESSIAN_22) {
    ss_zero(h22, 144);
    ss_triangle_area_hessian(xt[0], xt[1], xt[2], ha);
    for (int r = 0; r < 9; ++r)
      for (int s = 0; s < 9; ++s) h22[12 * r + s] = f_at * ha[9 * r + s];
    ss_add_outer12(h22, 9, 2.0 * lambda / a, gat, gat);
  }
  if (want & SS_WANT_HESSIAN_12) {
    ss_zero(h12, 144);
    ss_add_outer12(h12, 9, -2.0 * lambda * at / (a * a), ga, gat);
  }
  return value;
}

/* Adds an element's local terms (over `count` local vertices with global indices `vertex`)
 * into the global gradients and the CSC value arrays of the Hessian blocks: h11 and h22 in
 * the lower-triangle pattern (outer_lower), h12 in the full pattern (outer_full). For local
 * block (p, q), rank_lower[4p + q] is the rank of vertex[p] among the rows below vertex[q]'s
 * diagonal block in its block column (SS_NO_INDEX when vertex[p] < vertex[q]), and
 * rank_full[4p + q] its rank among all rows of that block column. */
SS_FN void ss_scatter_element(int count, const uint* vertex, uint want, const double* g1,
                              const double* g2, const double* h11, const double* h22,
                              const double* h12, SS_GLOBAL const uint* rank_lower,
                              SS_GLOBAL const uint* rank_full, SS_GLOBAL const uint* outer_lower,
                              SS_GLOBAL const uint* outer_full, SS_GLOBAL double* gradient_1,
                              SS_GLOBAL double* gradient_2, SS_GLOBAL double* hessian_11,
                              SS_GLOBAL double* hessian_22, SS_GLOBAL double* hessian_12) {
  for (int p = 0; p < count; ++p)
    for (int r = 0; r < 3; ++r) {
      if (want & SS_WANT_GRADIENT_1) gradient_1[3 * vertex[p] + r] += g1[3 * p + r];
      if (want & SS_WANT_GRADIENT_2) gradient_2[3 * vertex[p] + r] += g2[3 * p + r];
    }
  for (int p = 0; p < count; ++p)
    for (int q = 0; q < count; ++q) {
      const uint column_vertex = vertex[q];
      if (want & (SS_WANT_HESSIAN_11 | SS_WANT_HESSIAN_22)) {
        const uint rank = rank_lower[4 * p + q];
        if (p == q || rank != SS_NO_INDEX)
          for (int s = 0; s < 3; ++s) {
            const uint column_start = outer_lower[3 * column_vertex + s];
            for (int r = 0; r < 3; ++r) {
              if (p == q && r < s) continue;
              const uint at = p == q ? column_start + (uint)(r - s)
                                     : column_start + (uint)(3 - s) + 3u * rank + (uint)r;
              const int entry = (3 * p + r) * 12 + 3 * q + s;
              if (want & SS_WANT_HESSIAN_11) hessian_11[at] += h11[entry];
              if (want & SS_WANT_HESSIAN_22) hessian_22[at] += h22[entry];
            }
          }
      }
      if (want & SS_WANT_HESSIAN_12) {
        const uint rank = rank_full[4 * p + q];
        for (int s = 0; s < 3; ++s) {
          const uint column_start = outer_full[3 * column_vertex + s] + 3u * rank;
          for (int r = 0; r < 3; ++r)
            hessian_12[column_start + (uint)r] += h12[(3 * p + r) * 12 + 3 * q + s];
        }
      }
    }
}

/* Edge element `edge`: loads its stencil from s and t, computes its terms and, unless only the
 * value is wanted, scatters them. Returns the value. */
SS_FN double ss_shell_edge_element(uint edge, SS_GLOBAL const double* s, SS_GLOBAL const double* t,
                                   SS_GLOBAL const uint* stencils, double mu, double eta, uint want,
                                   SS_GLOBAL const uint* rank_lower,
                                   SS_GLOBAL const uint* rank_full,
                                   SS_GLOBAL const uint* outer_lower,
                                   SS_GLOBAL const uint* outer_full, SS_GLOBAL double* gradient_1,
                                   SS_GLOBAL double* gradient_2, SS_GLOBAL double* hessian_11,
                                   SS_GLOBAL double* hessian_22, SS_GLOBAL double* hessian_12) {
  uint vertex[4];
  for (int p = 0; p < 4; ++p) vertex[p] = stencils[4 * edge + p];
  const int interior = vertex[3] != SS_NO_INDEX;
  const int count = interior ? 4 : 3;
  double3 xs[4], xt[4];
  for (int p = 0; p < count; ++p) {
    xs[p] = vload3(vertex[p], s);
    xt[p] = vload3(vertex[p], t);
  }
  if (!interior) {
    xs[3] = xs[0];
    xt[3] = xt[0];
  }
  double g1[12], g2[12], h11[144], h22[144], h12[144];
  const double value = ss_shell_edge_term(xs, xt, interior, mu, eta, want, g1, g2, h11, h22, h12);
  if (want & ~SS_WANT_VALUE)
    ss_scatter_element(count, vertex, want, g1, g2, h11, h22, h12, rank_lower + 16 * edge,
                       rank_full + 16 * edge, outer_lower, outer_full, gradient_1, gradient_2,
                       hessian_11, hessian_22, hessian_12);
  return value;
}

/* Face element `face`, as ss_shell_edge_element. */
SS_FN double ss_shell_face_element(uint face, SS_GLOBAL const double* s, SS_GLOBAL const double* t,
                                   SS_GLOBAL const uint* faces, double lambda, uint want,
                                   SS_GLOBAL const uint* rank_lower,
                                   SS_GLOBAL const uint* rank_full,
                                   SS_GLOBAL const uint* outer_lower,
                                   SS_GLOBAL const uint* outer_full, SS_GLOBAL double* gradient_1,
                                   SS_GLOBAL double* gradient_2, SS_GLOBAL double* hessian_11,
                                   SS_GLOBAL double* hessian_22, SS_GLOBAL double* hessian_12) {
  uint vertex[4];
  double3 xs[3], xt[3];
  for (int p = 0; p < 3; ++p) {
    vertex[p] = faces[3 * face + p];
    xs[p] = vload3(vertex[p], s);
    xt[p] = vload3(vertex[p], t);
  }
  vertex[3] = SS_NO_INDEX;
  double g1[12], g2[12], h11[144], h22[144], h12[144];
  const double value = ss_shell_face_term(xs, xt, lambda, want, g1, g2, h11, h22, h12);
  if (want & ~SS_WANT_VALUE)
    ss_scatter_element(3, vertex, want, g1, g2, h11, h22, h12, rank_lower + 16 * face,
                       rank_full + 16 * face, outer_lower, outer_full, gradient_1, gradient_2,
                       hessian_11, hessian_22, hessian_12);
  return value;
}

#endif
