"""The dissertation's printed tables (Dessen 1988, Appendix A5.3, Section 10.1), transcribed.

For tests and the ``sensor-table`` report ONLY — the model never reads these (its
constants are in :class:`SensorParams`). Values are y·10³ as printed (3 digits) unless
said otherwise; ``None`` is a cell the table leaves empty. Indexing ``T[j][i]``: row j is
x2 = j mm, column i is x1 = i mm (the tables' "column no. i: x1 = (i-1) mm, row no. j:
x2 = (j-1) mm").
"""
from __future__ import annotations

N = None

# Table A5.1: measured y1 (first array) and y2 (second array), the parts kept parallel.
A5_1_Y1 = [
    [0, 80, 159, 239, 319, 398, 477, 555],
    [-2, 77, 156, 235, 314, 393, 470, 549],
    [-5, 73, 150, 227, 305, 381, 457, 530],
    [-10, 66, 140, 215, 289, 362, 434, 503],
    [-13, 58, 129, 200, 270, 339, 404, 467],
    [-17, 49, 115, 182, 246, 309, 368, 424],
    [-22, 39, 101, 161, 219, 274, 327, N],
    [-27, 30, 84, 138, 189, 238, N, N],
]
A5_1_Y2 = [
    [0, 0, -1, 0, 1, 3, 2, 5],
    [79, 77, 74, 70, 65, 62, 58, 53],
    [156, 152, 146, 139, 131, 120, 113, 101],
    [234, 228, 219, 208, 193, 179, 163, 146],
    [310, 302, 291, 276, 257, 236, 215, 190],
    [384, 375, 361, 341, 317, 290, 263, 230],
    [459, 447, 428, 404, 377, 344, 307, N],
    [532, 517, 496, 466, 431, 391, N, N],
]

# Table A5.2: y1 computed by (9.28) with relative leakage 0.56 (and misalignment α = 0.06,
# Fig. A5.4), and (second array) its difference from Table A5.1 (computed − measured).
A5_2_Y1 = [
    [0, 82, 164, 245, 325, 404, 481, 556],
    [-5, 77, 158, 238, 317, 395, 470, 543],
    [-10, 70, 150, 228, 305, 380, 452, 522],
    [-14, 63, 140, 215, 289, 360, 429, 494],
    [-18, 56, 129, 200, 270, 336, 400, 459],
    [-21, 48, 117, 183, 247, 309, 366, 417],
    [-23, 41, 104, 165, 223, 278, 328, N],
    [-25, 34, 90, 145, 197, 245, N, N],
]
A5_2_DIFF = [
    [0, 2, 5, 6, 6, 6, 4, 1],
    [-3, 0, 2, 3, 3, 2, 0, -6],
    [-5, 3, 0, 1, 0, -1, -5, -8],
    [-4, 3, 0, 0, 0, -2, -5, -9],
    [-5, 2, 0, 0, 0, -3, -4, -8],
    [-4, 1, 2, 1, 1, 0, -2, -7],
    [-1, 2, 3, 4, 4, 4, 1, N],
    [2, 4, 6, 7, 8, 7, N, N],
]
A5_2_LEAKAGE = 0.56        # a1/h0 (A5.3)
A5_2_MISALIGNMENT = 0.06   # rad (A5.3)

# Table A5.4: y5 at x1 = 0 over x5 (mm), and at x5 = 10 mm over x1 (mm).
A5_4_X1_0 = [(0, 0), (2, 92), (6, 270), (10, 430), (14, 568), (18, 677), (22, 762), (26, 822),
             (30, 864), (34, 894), (38, 913), (42, 926), (46, 933)]
A5_4_X5_10 = [(-7, 453), (-6, 447), (-5, 442), (-4, 438), (-3.5, 436), (-2, 432), (-1, 431),
              (0, 430), (4, 434), (8, 452)]
A5_4_X1_OFFSET_MM = 0.57   # p1 = x1 − 0.57 mm in that calibration (A5.3)

# Table A5.6: y1, y2 with a rotational deviation δ1 = 0.1 rad; x1, x2 = 0, 2, 4, 6 mm.
A5_6_DELTA1 = 0.1
A5_6_X = (0, 2, 4, 6)
A5_6_Y1 = [[0, 158, 316, 462], [-6, 148, 301, 448], [-14, 127, 265, 394], [-21, 98, 214, 316]]
A5_6_Y2 = [[0, 0, -1, 10], [160, 147, 130, 110], [316, 295, 258, 214], [470, 437, 381, 309]]
A5_6_COUPLING_ERROR = 0.03  # "approximately 3 %" at δ1 = 0.1 rad (A5.3)

# Section 10.1: inversion errors.
NEWTON_REL_ERROR_2IT = 1e-3                       # relative, after two iterations of (10.5)
POLY_MAX_ERROR_MM = {0: 0.3, 2: 0.04, 4: 0.012}   # c_r polynomial of order 0, 2, 4 (10.6)
AXIAL_POLY_MAX_ERROR_MM = {2: 0.25, 4: 0.1}       # c_a of order 2, 4 (10.7), |y5 range| ≈ ±20 mm
AXIAL_COUPLING_PER_MM2 = 0.93e-3                  # (10.8)
