"""The layout of the certified motion check's scratch arrays (docs/model.md 14): which matrix
of ``mats`` (N_MATS x 6 x 6) and which vector of ``vecs`` (N_VECS x 6) holds what. The arrays
come from :func:`sgpgrid.model._kernels.certify.new_scratch`.
"""

from __future__ import annotations

# matrices of the scratch array: K_n at the point, over the box, dK_n/dt over the box
KLO, KHI, BLO, BHI, DLO, DHI = 0, 1, 2, 3, 4, 5
KMID, KRAD, DMID, DRAD, BMID, BRAD = 6, 7, 8, 9, 10, 11
LU, XM, YM, ZM, GM, TMP, CM, ZB, CD, PA, PE = 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22
N_MATS = 23
# vectors: |u_i|^2 at the point (lo, hi), over the box (lo, hi, d lo, d hi), |Y| 1, weights,
# the row scales s, the LU's reciprocal pivots, norms of C, X, Y, PERRON's vectors
GPT, GBOX, VY, WT, WT2, SC, DI, NRM, PV, MV = 0, 2, 6, 7, 8, 9, 10, 11, 12, 13
N_VECS = 14
