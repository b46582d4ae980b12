"""The paper's published figures (Au, Chung and Chen; SPEC section 7), for comparison."""

# Table 1: n -> (unfiltered volume, unfiltered cells, filtered volume, filtered cells, seconds)
TABLE1 = {
    11: (2.736000, 38, 2.376000, 33, 0.18),
    21: (2.799000, 311, 2.763000, 307, 0.27),
    51: (2.707776, 4701, 2.702016, 4691, 1.97),
    101: (2.710872, 37651, 2.709864, 37637, 9.98),
    201: (2.712906, 301434, 2.712609, 301401, 69.50),
    501: (2.712505, 4709210, 2.712474, 4709156, 1079.14),
    801: (2.712406, 19288219, 2.712369, 19287955, 4479.34),
}
# Table 2: n -> (negative volume, cells, positive volume, cells, seconds)
TABLE2 = {
    11: (1.944000, 27, 5.544000, 77, 14),
    16: (2.816000, 132, 5.482667, 257, 2 * 60 + 12),
    21: (2.925000, 325, 5.517000, 613, 10 * 60 + 58),
    26: (2.884608, 626, 5.488128, 1191, 39 * 60 + 51),
    31: (2.874667, 1078, 5.464000, 2049, 3600 + 47 * 60),
    41: (2.919375, 2595, 5.510250, 4898, 9 * 3600 + 19 * 60),
    51: (2.926080, 5080, 5.512896, 9571, 36 * 3600),
}
# Table 3 as printed (its rows do not add up; SPEC section 4 and the closing note)
TABLE3 = {
    "positive": 85_766_121,
    "negative": 73_089_637,
    "total_usable": 85_700_522,
    "unreachable": 65_599,
    "entire": 85_766_121,
}
EVALUATE_21 = 352.0  # seconds, 21^6 Eq. 17 grid: Jacobian evaluation
FLOOD_FILL_21 = 166.0  # seconds, same grid: bwconncomp
JIANG_GOSSELIN = 2.758013
