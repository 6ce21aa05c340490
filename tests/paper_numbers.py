"""The paper's published figures, for the tests that reproduce them and the benchmarks that
simulate its studies (plain data: no Django)."""

# Table 1, left: % first, % second, % no preference over all emotions (600 comparisons per pair).
TABLE_1 = {
    ("base", "decomp"): (36, 37, 28),
    ("base", "regions"): (34, 48, 18),
    ("base", "full"): (34, 53, 13),
    ("decomp", "regions"): (35, 39, 25),
    ("decomp", "full"): (33, 51, 16),
    ("regions", "full"): (30, 50, 20),
    ("full", "original"): (14, 82, 4),
}

# Section 5.2.3: recognition rates per (system, condition), 1,200 ratings each.
RECOGNITION = {
    ("original", "av"): 0.73,
    ("regions", "av"): 0.77,
    ("regions", "video"): 0.52,
    ("regions", "audio"): 0.68,
}
