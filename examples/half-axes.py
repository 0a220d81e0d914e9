#!/usr/bin/env python3
"""half-axes.py STACK > TSV: the half axes of every shell of a positions stack (paper, Fig. 3).

Per frame (from `fstack unpack` OBJ output): the principal directions of the vertex positions
(eigenvectors of their covariance about the centroid), the half axis along each = the largest
|projection| of a vertex onto it, reported as a_x, a_y, a_z by the coordinate axis the direction
is closest to (so that an axis keeps its name when two half axes cross), and the signed
eccentricity of the ellipse with half axes a_x, a_y that Fig. 3 plots:
e = sign(a_x - a_y) sqrt(1 - (min/max)^2), so the curve through the sphere (e = 0) between a
prolate-in-x and a prolate-in-y keyframe is not folded into a kink by the absolute value.
Columns: k (the frame time), a_x, a_y, a_z, eccentricity.
Python standard library only; `fstack` must be on PATH.
"""
import math
import os
import subprocess
import sys
import tempfile


def read_obj_vertices(path):
    with open(path) as f:
        return [tuple(float(c) for c in line.split()[1:4]) for line in f if line.startswith("v ")]


def jacobi_eigenvectors(a):
    """Eigenvectors (columns of the returned 3x3 list) of a symmetric 3x3 matrix, by cyclic Jacobi."""
    a = [row[:] for row in a]
    v = [[1.0 if i == j else 0.0 for j in range(3)] for i in range(3)]
    for _ in range(50):
        off = sum(a[i][j] ** 2 for i in range(3) for j in range(3) if i != j)
        if off < 1e-30:
            break
        for p, q in ((0, 1), (0, 2), (1, 2)):
            if abs(a[p][q]) < 1e-300:
                continue
            theta = 0.5 * math.atan2(2 * a[p][q], a[q][q] - a[p][p])
            c, s = math.cos(theta), math.sin(theta)
            for k in range(3):  # a <- a J
                akp, akq = a[k][p], a[k][q]
                a[k][p], a[k][q] = c * akp - s * akq, s * akp + c * akq
            for k in range(3):  # a <- J^T a
                apk, aqk = a[p][k], a[q][k]
                a[p][k], a[q][k] = c * apk - s * aqk, s * apk + c * aqk
            for k in range(3):  # v <- v J
                vkp, vkq = v[k][p], v[k][q]
                v[k][p], v[k][q] = c * vkp - s * vkq, s * vkp + c * vkq
    return [[v[i][j] for i in range(3)] for j in range(3)]


def half_axes(points):
    n = len(points)
    centre = [sum(p[i] for p in points) / n for i in range(3)]
    d = [[p[i] - centre[i] for i in range(3)] for p in points]
    cov = [[sum(q[i] * q[j] for q in d) / n for j in range(3)] for i in range(3)]
    axes = [0.0, 0.0, 0.0]
    for u in jacobi_eigenvectors(cov):
        coordinate = max(range(3), key=lambda i: abs(u[i]))
        axes[coordinate] = max(abs(sum(q[i] * u[i] for i in range(3))) for q in d)
    return axes


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: half-axes.py STACK > TSV")
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(["fstack", "-q", "unpack", sys.argv[1], os.path.join(tmp, "f-%d.obj")], check=True)
        frames = sorted(int(name[2:-4]) for name in os.listdir(tmp))
        print("k\ta_x\ta_y\ta_z\teccentricity")
        for k in frames:
            ax, ay, az = half_axes(read_obj_vertices(os.path.join(tmp, f"f-{k}.obj")))
            e = math.copysign(math.sqrt(max(0.0, 1 - (min(ax, ay) / max(ax, ay)) ** 2)), ax - ay)
            print(f"{k}\t{ax:.6f}\t{ay:.6f}\t{az:.6f}\t{e:.6f}")


if __name__ == "__main__":
    main()
