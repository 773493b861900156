"""The reproduction report: the table, the self-contained page,
the verdicts' exit code and two reports side by side."""
import json

import numpy as np
import pytest

from taichi_film.studies.report import compare, load_report, write_comparison, write_report

ROWS = [{"id": "sec2.eps1", "section": "II", "statement": "eps1 ~ 0.0032", "measured": "eps1 = 0.002914",
         "holds": True, "tolerance": "within 15 %", "command": "python -c ..."},
        {"id": "Fig. 7", "section": "III", "statement": "a blister | halts", "measured": "no_growth",
         "holds": False, "tolerance": "class halted blister", "command": "python scenes/detachment_window.py"}]


def test_the_report_has_a_row_per_statement_and_its_page_holds_its_images(tmp_path):
    import imageio.v2 as imageio

    png = tmp_path / "fig.png"
    imageio.imwrite(png, np.zeros((4, 4, 3), np.uint8))
    page = write_report(tmp_path / "r", ROWS, {"title": "T", "wall time": "3 s"},
                        [{"title": "Figs", "path": png, "caption": "the paper's caption"}])
    md = (tmp_path / "r" / "report.md").read_text()
    assert "1 of 2 statements hold; differ: Fig. 7." in md and md.count("\n| ") == 3  # header + 2 rows
    assert "a blister \\| halts" in md and "The paper: the paper's caption" in md
    text = page.read_text()
    assert text.count("<tr class=") == 2 and "<tr class='differs'>" in text and "data:image/png;base64," in text
    assert "src='fig.png'" not in text  # nothing the page needs lies beside it
    assert load_report(tmp_path / "r")["rows"] == json.loads(json.dumps(ROWS))


def test_two_reports_side_by_side_mark_the_verdicts_that_differ(tmp_path):
    a = {"rows": ROWS}
    b = {"rows": [dict(ROWS[0]), dict(ROWS[1], holds=True, measured="halted_blister"),
                  dict(ROWS[0], id="Fig. 8", statement="polygons")]}
    rows = compare(a, b)
    assert [(r["id"], r["differs"]) for r in rows] == [("sec2.eps1", False), ("Fig. 7", True), ("Fig. 8", True)]
    assert rows[2]["verdict_a"] == "absent" and rows[1]["verdict_b"] == "holds"
    path = write_comparison(tmp_path, rows, "A", "B")
    assert "2 of 3 verdicts differ: Fig. 7, Fig. 8." in path.read_text()
    with pytest.raises(ValueError, match="holds no report"):
        load_report(tmp_path / "nothing")


def test_reproduce_compare_exits_1_where_a_verdict_differs(tmp_path, capsys):
    from taichi_film.cli import main

    write_report(tmp_path / "a", ROWS, {"title": "A"})
    write_report(tmp_path / "b", [ROWS[0], dict(ROWS[1], holds=True)], {"title": "B"})
    assert main(["reproduce", "--compare", str(tmp_path / "a"), str(tmp_path / "b"), "--out", str(tmp_path / "c")]) == 1
    assert "1 of 2 verdicts differ: Fig. 7" in capsys.readouterr().out
    assert main(["reproduce", "--compare", str(tmp_path / "a"), str(tmp_path / "a"), "--out", str(tmp_path / "c")]) == 0


def test_the_statements_wanted_classes_and_their_verdicts():
    """stripe_rows: eps1 within 15 % of the paper's 0.0032 holds, 25 % off does not; a class
    other than the one wanted fails its row."""
    from taichi_film.presets.reproduce import stripe_rows
    from taichi_film.studies.catalogue import STRIPE

    results = {("stripe", nu, r): {"nu": nu, "ratio": r, "pattern": want} for pts in STRIPE.values()
               for nu, r, want in pts}
    rows = {r["id"]: r for r in stripe_rows(0.002914, results)}
    assert all(r["holds"] for r in rows.values()) and "-8.9%" in rows["sec2.eps1"]["measured"]
    results[("stripe", 0.0, 4.37)] = {"nu": 0.0, "ratio": 4.37, "pattern": "varicose"}
    rows = {r["id"]: r for r in stripe_rows(0.0024, results)}
    assert not rows["sec2.eps1"]["holds"] and not rows["sec2.deep"]["holds"] and rows["sec2.eps2"]["holds"]


@pytest.mark.skipif(__import__("taichi_film.studies.report", fromlist=["browser"]).browser() is None,
                    reason="no Chromium here (.ci/run installs Debian's chromium)")
def test_the_page_renders_in_a_real_browser_with_its_images_and_a_row_per_statement(tmp_path):
    """Headless Chromium loads report.html from disk alone: both images load (one is the
    figure, one a second figure), the table has a row per statement, and a screenshot is
    written."""
    import imageio.v2 as imageio

    from taichi_film.studies.report import open_in_browser

    figures = []
    for k in range(2):
        png = tmp_path / f"fig{k}.png"
        imageio.imwrite(png, np.full((20, 30, 3), 80 * k, np.uint8))
        figures.append({"title": f"Fig {k}", "path": png, "caption": "c"})
    page = write_report(tmp_path / "r", ROWS, {"title": "T"}, figures)
    for f in figures:
        f["path"].unlink()  # the page must not need them
    seen = open_in_browser(page, screenshot=tmp_path / "shot.png")
    assert seen == {"images": 2, "images_loaded": 2, "rows": len(ROWS)}
    assert imageio.imread(tmp_path / "shot.png").shape[1] == 1200


def test_an_undecided_statement_is_shown_as_such_and_does_not_count_as_differing(tmp_path):
    from taichi_film.studies.report import summary

    rows = [ROWS[0], dict(ROWS[0], id="sec3.L2", holds=None, measured="exponent 0.26 (95 % -0.01 .. 0.53)")]
    assert summary(rows) == "1 of 2 statements hold; undecided: sec3.L2"
    page = write_report(tmp_path, rows, {"title": "T"})
    assert "<tr class='undecided'>" in page.read_text() and "| undecided |" in (tmp_path / "report.md").read_text()
    a, b = {"rows": rows}, {"rows": [ROWS[0], dict(rows[1], holds=True)]}
    assert [r["differs"] for r in compare(a, b)] == [False, True]  # undecided -> holds is a change


@pytest.mark.slow
def test_two_real_quick_reports_agree_and_compare_marks_a_changed_verdict(tmp_path, capsys):
    """Two `reproduce --quick --only` runs of the same statements (a stripe point, the eps1
    formula, the no-growth case on 120^2) into two folders: the same rows word for word,
    --compare exits 0; with one verdict changed in the second, it exits 1 and names it."""
    from taichi_film.cli import main

    only = ["sec2.deep", "sec2.eps1_formula", "below"]
    folders = []
    for name in ("a", "b"):
        assert main(["reproduce", "--quick", "--only", *only, "--out", str(tmp_path / name), "--workers", "1",
                     "--no-progress"]) == 0
        folders.append(tmp_path / name / "only" / "sec2.deep_sec2.eps1_formula_below")
    a, b = (load_report(f) for f in folders)
    assert [r["id"] for r in a["rows"]] == ["sec2.eps1_formula", "sec2.deep", "below"]
    assert a["rows"] == b["rows"] and all(r["holds"] for r in a["rows"])
    assert "varicose_deep" in a["rows"][1]["measured"] and "no_growth" in a["rows"][2]["measured"]
    assert main(["reproduce", "--compare", *map(str, folders), "--out", str(tmp_path / "c")]) == 0
    report = json.loads((folders[1] / "report.json").read_text())
    report["rows"][2]["holds"] = False  # as another version of the code would have found
    (folders[1] / "report.json").write_text(json.dumps(report))
    capsys.readouterr()
    assert main(["reproduce", "--compare", *map(str, folders), "--out", str(tmp_path / "c")]) == 1
    assert "1 of 3 verdicts differ: below" in capsys.readouterr().out
    assert "| below |" in (tmp_path / "c" / "compare.md").read_text()


def test_eps2_is_bracketed_by_the_last_column_and_the_first_wrinkle_at_nu_one_third():
    from taichi_film.presets.reproduce import eps2_bracket

    line = [{"nu": 1 / 3, "ratio": r, "pattern": "euler" if r < 6.6 else "undulating"} for r in (6.0, 6.5, 7.0, 7.5)]
    assert eps2_bracket(line + [{"nu": 0.3, "ratio": 6.5, "pattern": "undulating"}]) == \
        "; on the grid eps2/eps1 lies in (6.5, 7] at nu = 1/3"
    assert eps2_bracket([dict(p, pattern="undulating") for p in line]) == ""  # no column below: no bracket
    assert eps2_bracket([]) == ""


def test_the_figures_come_from_the_kept_arrays_beside_the_papers_captions(tmp_path):
    """Figs. 3-5 from the stripe points' heights, Figs. 6-10 from the runs' snapshots, each
    with the paper's caption; a statement whose arrays are missing gets no figure."""
    from taichi_film.presets.reproduce import delamination_figures, stripe_figures, stripe_scenes
    from taichi_film.studies.catalogue import CAPTIONS

    third = stripe_scenes()[0]
    band = np.abs(np.sin(np.linspace(0, 6, 200)))[None, :] * np.ones((24, 1), np.float32)
    results = {("stripe", third.nu, r): {"pattern": "euler", "_arrays": {"heights": band}} for r in third.ratios}
    n, k = 60, 3
    snaps = {"snap_heights": np.zeros((k, n * n), np.float32), "snap_attached": np.ones((k, n * n), bool)}
    results[("sec3", "Fig. 10")] = {"size": n, "eps": 0.065, "k_h": 0.01, "morphology": "single_cord", "tau": 300.0,
                                    "stopped": "quiet", "snapshot_tau": [100.0, 200.0, 300.0], "_arrays": snaps}
    figs = stripe_figures(results, tmp_path) + delamination_figures(results, tmp_path)
    assert [f["caption"] for f in figs] == [CAPTIONS["Fig. 3"], CAPTIONS["Fig. 10"]]
    assert all(f["path"].stat().st_size > 1000 for f in figs)
    assert "stopped at tau = 300, quiet" in figs[1]["title"]
