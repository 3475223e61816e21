"""Batched 3×3 linear algebra over samples, in closed form.

One ``np.linalg.solve`` or ``svd`` on a single 3×3 costs ~6 µs from Python; these work on all N samples at once
through (N,) arrays of matrix entries (entry-major layout, ``J[i, j]`` is entry (i, j) of every sample).
"""

from __future__ import annotations

import numpy as np

from loopkin.inputs import FloatArray


def inverse3(J: FloatArray) -> FloatArray:
    """``(3, 3, N)`` inverses of ``J`` (3, 3, N) (entry-major: ``J[i, j]`` is entry (i, j) of every sample) by the
    adjugate over the determinant; inf/NaN where J is singular."""
    (a, b, c), (d, e, f), (g, h, i) = J
    adj = np.empty(J.shape)  # adj = cofactor matrixᵀ (C order: its 9 rows are views), entry = p q − s u in place
    cofactors = (
        ((e, i), (f, h)),
        ((c, h), (b, i)),
        ((b, f), (c, e)),
        ((f, g), (d, i)),
        ((a, i), (c, g)),
        ((c, d), (a, f)),
        ((d, h), (e, g)),
        ((b, g), (a, h)),
        ((a, e), (b, d)),
    )
    for entry, ((p, q), (s, u)) in zip(adj.reshape(9, -1), cofactors, strict=True):
        np.multiply(p, q, out=entry)
        entry -= s * u
    det = a * adj[0, 0] + b * adj[1, 0] + c * adj[2, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        adj /= det
    return adj


def apply3(M: FloatArray, x: FloatArray) -> FloatArray:
    """``(N, 3)`` M x per sample, for M (3, 3, N) entry-major and x (N, 3)."""
    x0, x1, x2 = x[:, 0], x[:, 1], x[:, 2]
    out = np.empty((x.shape[0], 3))
    for row in range(3):
        out[:, row] = M[row, 0] * x0 + M[row, 1] * x1 + M[row, 2] * x2
    return out


def _largest_eigenvalue(
    s00: FloatArray, s01: FloatArray, s02: FloatArray, s11: FloatArray, s12: FloatArray, s22: FloatArray
) -> FloatArray:
    """``(N,)`` largest eigenvalue of symmetric 3×3 matrices given by their upper triangle (N,) each, by the
    trigonometric closed form of the characteristic cubic (Smith 1961)."""
    mean = (s00 + s11 + s22) / 3.0
    b00, b11, b22 = s00 - mean, s11 - mean, s22 - mean
    off = s01 * s01 + s02 * s02 + s12 * s12
    p = np.sqrt((b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * off) / 6.0)
    det_b = b00 * (b11 * b22 - s12 * s12) - s01 * (s01 * b22 - s12 * s02) + s02 * (s01 * s12 - b11 * s02)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.minimum(np.maximum(det_b / (2.0 * p**3), -1.0), 1.0)  # np.clip's numbers, without its wrapper
    largest = mean + 2.0 * p * np.cos(np.arccos(r) / 3.0)
    return np.asarray(np.where(p > 0.0, largest, mean), dtype=float)


#: Below |det J| = DET_FLOOR·‖J‖_F³ the closed-form condition number is not trusted (see :func:`condition_numbers`).
DET_FLOOR = 1e-9


def condition_numbers(jac: FloatArray) -> FloatArray:
    """``(N,)`` 2-norm condition numbers of 3×3 Jacobians ``jac`` (N, 3, 3); inf where singular, NaN where J holds
    NaN.

    Closed form where it is accurate. With λ1 ≥ λ2 ≥ λ3 the eigenvalues of JᵀJ (σᵢ²): λ1 from the trigonometric
    form of the cubic, λ2 from λ2 + λ3 = tr − λ1 and λ2 λ3 = det(J)² / λ1, and cond = σ1 / σ3 = λ1 √λ2 / |det J|;
    several times faster than a batched SVD. Its rounding error grows like eps·‖J‖³/|det J|, so samples with
    |det J| ≤ :data:`DET_FLOOR`·‖J‖_F³ (cond ≳ 1e8, or a rank-deficient J, where det and the cubic are round-off and
    the ratio could even look well conditioned) are recomputed by ``np.linalg.svd``. Relative error ≤ ~1e-7
    against ``s[0] / s[-1]`` of the SVD.
    """
    jac = np.asarray(jac, dtype=float)
    J = np.ascontiguousarray(jac.transpose(1, 2, 0))  # (3, 3, N)
    (a, b, c), (d, e, f), (g, h, i) = J
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    m0, m1, m2 = J[:, 0], J[:, 1], J[:, 2]  # columns (3, N)
    gram = [np.einsum("kn,kn->n", x, y) for x, y in ((m0, m0), (m0, m1), (m0, m2), (m1, m1), (m1, m2), (m2, m2))]
    lam1 = _largest_eigenvalue(*gram)
    trace = gram[0] + gram[3] + gram[5]
    with np.errstate(divide="ignore", invalid="ignore"):
        rest, product = trace - lam1, det * det / lam1  # λ2 + λ3, λ2 λ3
        lam2 = 0.5 * (rest + np.sqrt(np.maximum(rest * rest - 4.0 * product, 0.0)))
        cond = np.asarray(lam1 * np.sqrt(lam2) / np.abs(det), dtype=float)
    scale = trace**1.5  # ‖J‖_F³
    finite = np.isfinite(scale)
    redo = finite & ~(np.abs(det) > DET_FLOOR * scale)
    if redo.any():
        s = np.linalg.svd(jac[redo], compute_uv=False)
        with np.errstate(divide="ignore", invalid="ignore"):
            cond[redo] = s[:, 0] / s[:, -1]
    cond[~finite] = np.nan
    return cond
