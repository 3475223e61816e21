"""The jerk-limited law's LP (:mod:`loopkin.speedlaw.jerk`): one HiGHS model (highspy) kept across the rounds of
the sequential LP, warm-started (:class:`WarmLP`)."""

from __future__ import annotations

from typing import Any

import highspy
import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from loopkin.inputs import FloatArray


class WarmLP:
    """One HiGHS model kept across the rounds of the sequential LP: the rows never change, only their bounds and
    the objective do, so each round starts the dual simplex from the last round's basis (a warm start).

    ``blocks``: (matrix (R, 2m) in the unscaled variables z, lower (R,) or None, upper (R,) or None), stacked in
    order; ``D`` the diagonal variable scaling (z = D z_s); ``col_lo``, ``col_hi`` bounds on z. Every row is
    normalised by its largest coefficient (in the scaled variables), once; :meth:`bounds` takes bounds in the
    rows' own units and scales them the same way."""

    def __init__(
        self,
        blocks: list[tuple[sp.csr_matrix, FloatArray | None, FloatArray | None]],
        D: sp.dia_matrix,
        col_lo: FloatArray,
        col_hi: FloatArray,
    ) -> None:
        A = sp.vstack([M for M, _, _ in blocks]).tocsr() @ D
        norm = np.maximum(abs(A).max(axis=1).toarray().ravel(), 1e-300)
        A = (sp.diags(1.0 / norm) @ A).tocsc()
        self.norm: FloatArray = norm
        self.scale: FloatArray = np.asarray(D.diagonal(), dtype=float)
        sizes = [M.shape[0] for M, _, _ in blocks]
        self.starts = np.concatenate([[0], np.cumsum(sizes)])
        lo = np.concatenate(
            [np.full(n, -np.inf) if b is None else b for (_, b, _), n in zip(blocks, sizes, strict=True)]
        )
        hi = np.concatenate(
            [np.full(n, np.inf) if b is None else b for (_, _, b), n in zip(blocks, sizes, strict=True)]
        )
        lp = highspy.HighsLp()
        lp.num_col_, lp.num_row_ = A.shape[1], A.shape[0]
        lp.col_cost_ = np.zeros(A.shape[1])
        lp.col_lower_, lp.col_upper_ = _highs_finite(col_lo / self.scale), _highs_finite(col_hi / self.scale)
        lp.row_lower_, lp.row_upper_ = _highs_finite(lo / norm), _highs_finite(hi / norm)
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = A.indptr, A.indices, A.data
        self.highs: Any = highspy.Highs()  # type: ignore[no-untyped-call]  # (highspy leaves it unannotated)
        self.highs.setOptionValue("output_flag", False)
        self.highs.passModel(lp)

    def block(self, b: int) -> NDArray[np.int32]:
        """The row indices of block ``b``."""
        return np.arange(self.starts[b], self.starts[b + 1], dtype=np.int32)

    def bounds(self, index: NDArray[np.int32], lo: FloatArray, hi: FloatArray) -> None:
        """New bounds ``lo`` ≤ row ≤ ``hi`` of the rows ``index`` (in the rows' own units)."""
        norm = self.norm[index]
        self.highs.changeRowsBounds(index.size, index, _highs_finite(lo / norm), _highs_finite(hi / norm))

    def columns(self, index: NDArray[np.intp], hi: FloatArray) -> None:
        """New upper bounds ``hi`` on the x columns ``index`` (lower bound 0)."""
        idx = index.astype(np.int32)
        self.highs.changeColsBounds(idx.size, idx, np.zeros(idx.size), _highs_finite(hi / self.scale[index]))

    def solve(self, cost: FloatArray) -> FloatArray | None:
        """The minimiser z of ``cost`` · z (unscaled), or None when HiGHS finds no optimum."""
        c = cost * self.scale
        c = c / max(float(np.abs(c).max()), 1e-300)
        n = c.size
        self.highs.changeColsCost(n, np.arange(n, dtype=np.int32), c)
        self.highs.run()
        if self.highs.getModelStatus() != highspy.HighsModelStatus.kOptimal:
            return None
        return np.asarray(self.highs.getSolution().col_value, dtype=float) * self.scale


def _highs_finite(v: FloatArray) -> FloatArray:
    """``v`` with ±inf as HiGHS's infinity."""
    return np.clip(v, -highspy.kHighsInf, highspy.kHighsInf)
