"""The Sec. II statements' verdicts (taichi_film.studies.paper) on made-up measurements: each
holds where the numbers say what the paper says, and fails (or stays undecided) where not."""
import math

import pytest

from taichi_film.studies.paper import deep_spacing_row, eps1_rows, first_instabilities, length_rows, nu_c_row, wedge_row


def formula(n, k_b, delta):
    return 4 * math.pi ** 2 * k_b / (n + delta) ** 2


def test_eps1_formula_holds_for_one_width_offset_and_fails_for_another_law():
    exact = {(n, k): formula(n, k, 2.0) for n in (12, 24, 48) for k in (0.05, 0.1)}
    value, law = eps1_rows(exact)
    assert law["holds"] and "n + 2.00 rows" in law["measured"] and "within 0.00%" in law["measured"]
    assert value["holds"] and value["id"] == "sec2.eps1"  # 4 pi^2 0.05 / 26^2 = 0.00292, -8.8 % from 0.0032
    # a threshold that goes as 1/n (not 1/n^2): no single offset fits
    wrong = {(n, k): formula(24, k, 2.0) * 24 / n for n in (12, 24, 48) for k in (0.05, 0.1)}
    assert not eps1_rows(wrong)[1]["holds"]
    # the formula exact, but with a stripe 6 rows wider than its detached rows: out of [0, 3]
    assert not eps1_rows({(n, k): formula(n, k, 6.0) for n in (12, 24) for k in (0.05,)})[1]["holds"]
    assert not eps1_rows({(24, 0.05): 0.0024})[0]["holds"]  # 25 % below 0.0032


def grid(first_class):
    """A stripe grid: at each nu the column holds to 5.0, then breaks into first_class(nu)."""
    return [{"nu": nu, "ratio": r, "pattern": "euler" if r <= 5.0 else first_class(nu) if r <= 6.0 else "undulating"}
            for nu in (0.1, 0.2, 0.24, 0.3) for r in (4.0, 5.0, 5.5, 6.0, 7.0)]


def test_nu_c_lies_between_the_last_symmetric_and_the_first_undulating_line():
    row = nu_c_row(grid(lambda nu: "varicose" if nu < 0.22 else "undulating"))
    assert row["holds"] and row["measured"].startswith("nu_c = 0.220 +- 0.020")
    assert first_instabilities(grid(lambda nu: "varicose"))[0.1] == ("varicose", 5.5)
    # the boundary at 0.15: further from 0.25 than 0.05
    assert not nu_c_row(grid(lambda nu: "varicose" if nu < 0.15 else "undulating"))["holds"]
    # a line in between whose column turns symmetric first, above one that undulates first: the
    # two modes are nearly degenerate there, and the boundary is the zone between the clean lines
    line = [{"nu": 0.26, "ratio": r, "pattern": "euler" if r <= 5.0 else "varicose"} for r in (4.0, 5.0, 5.5)]
    zone = grid(lambda nu: "varicose" if nu < 0.22 else "undulating") + line
    row = nu_c_row(zone)
    assert row["holds"] and row["measured"].startswith("nu_c = 0.250 +- 0.050") and "between them 0.24, 0.26" in \
        row["measured"]
    # the same with the zone reaching 0.4 (a symmetric-first line at 0.3): 0.2 wide, too wide to be one boundary
    wide = [dict(p, pattern="varicose") if p["nu"] == 0.3 and p["ratio"] == 5.5 else p for p in zone]
    wide += [{"nu": 0.4, "ratio": r, "pattern": "euler" if r <= 5.0 else "undulating"} for r in (4.0, 5.0, 5.5)]
    assert not nu_c_row(wide)["holds"] and "nu_c = 0.300 +- 0.100" in nu_c_row(wide)["measured"]
    # the order reversed (undulating below, symmetric above): no such boundary
    assert not nu_c_row(grid(lambda nu: "undulating" if nu < 0.22 else "varicose"))["holds"]
    # every line symmetric first: no boundary on the grid at all
    assert "no such boundary" in nu_c_row(grid(lambda nu: "varicose_deep"))["measured"]


def test_the_wedge_is_narrow_and_the_wrinkle_wins_at_large_strain():
    narrow = grid(lambda nu: "varicose" if nu < 0.22 else "undulating")
    row = wedge_row(narrow, 0.22)
    assert row["holds"] and "5.5 to below 7 at nu = 0.1 (x 1.27)" in row["measured"]
    # symmetric at nu = 0.1 from 4.0 to below 7: x 1.75, the bound itself, still holds ...
    bound = [dict(p, pattern="varicose") if p["nu"] == 0.1 and 4.0 <= p["ratio"] <= 6.0 else p for p in narrow]
    assert wedge_row(bound, 0.22)["holds"]
    # ... from 3.0: x 2.33, not a narrow wedge
    wide = bound + [{"nu": 0.1, "ratio": 3.0, "pattern": "varicose"}]
    assert not wedge_row(wide, 0.22)["holds"]
    # below nu = 0.05 the paper says nothing of the wedge: a wide symmetric range there is allowed
    low = [{"nu": 0.0, "ratio": r, "pattern": "varicose_deep" if r < 7 else "undulating"} for r in (3.0, 5.0, 6.0, 7.0)]
    assert wedge_row(narrow + low, 0.22)["holds"]
    late = [dict(p, pattern="varicose_deep") if p["ratio"] == 7.0 and p["nu"] == 0.2 else p for p in narrow]
    assert not wedge_row(late, 0.22)["holds"]  # symmetric at the largest strain: the wrinkle does not win


@pytest.mark.parametrize("lo, hi, verdict", [(0.33, 0.56, True), (-0.01, 0.53, None), (-0.6, -0.1, False)])
def test_a_scaling_statement_holds_fails_or_is_undecided_by_its_interval(lo, hi, verdict):
    found = [{"fit": "stripe width ~ L1^b", "variable": "L1", "exponent": (lo + hi) / 2, "lo": lo, "hi": hi, "n": 12}]
    l1, l2 = length_rows(found)
    assert l1["holds"] is verdict and l1["id"] == "sec3.L1"
    assert l2["measured"] == "not measured" and l2["holds"] is False


def band(valleys: int, length: int = 200, rows: int = 24):
    """A varicose band whose crest dips to 0.1 of its height at ``valleys`` evenly spaced places."""
    import numpy as np

    x = np.arange(length)
    crest = 1.0 - 0.9 * (np.cos(2 * np.pi * valleys * x / length) > 0.95)
    return np.sin(np.pi * (np.arange(rows)[:, None] + 0.5) / rows) * crest[None, :]


def test_deep_valleys_are_counted_along_the_stripe_and_their_crowding_is_the_statement():
    import numpy as np

    from taichi_film.studies.stripe import deep_valleys

    assert [deep_valleys(band(n)) for n in (1, 2, 5)] == [1, 2, 5]
    assert deep_valleys(np.roll(band(3), 3, axis=1)) == 3  # a valley across the stripe's periodic seam counts once
    assert deep_valleys(np.zeros((24, 200))) == 0 and deep_valleys(np.ones((24, 200))) == 0

    def point(nu, ratio, n):
        return {"nu": nu, "ratio": ratio, "pattern": "varicose_deep", "_arrays": {"heights": band(n)}}

    closer = [point(0.0, 4.4, 3), point(0.0, 5.0, 4), point(-0.1, 4.0, 4), point(-0.1, 5.0, 6)]
    row = deep_spacing_row(closer)
    assert row["holds"] is True and "nu = 0: 3 at 4.4, 4 at 5" in row["measured"]
    assert deep_spacing_row(closer + [point(0.0, 5.5, 2)])["holds"] is False  # fewer valleys at a larger eps
    assert deep_spacing_row(closer[:1] + closer[2:3])["holds"] is None  # one deep point per line: cannot tell
