"""The reproduction report: the paper's statements, what was measured, and a verdict each.

A report is a list of rows, one per statement of the paper, each a dict::

    id          a short name ("sec2.eps1", "Fig. 7", ...)
    section     "II" or "III"
    statement   the paper's words, or its value
    measured    what this run found (text)
    holds       True / False, or None where the measurement cannot tell ("undecided")
    tolerance   what counts as holding
    command     the command that reruns that row

:func:`write_report` writes ``report.md``, ``report.html`` (one self-contained page: its
images embedded as data URIs) and ``report.json`` (the rows and the run's record, which
:func:`compare` reads).  :func:`compare` puts two reports' rows side by side and marks the
statements whose verdict differs.
"""
from __future__ import annotations

import base64
import html
import json
from pathlib import Path

__all__ = ["summary", "write_report", "load_report", "compare", "write_comparison", "markdown", "html_page", "browser",
           "open_in_browser"]

COLUMNS = ("id", "statement", "measured", "verdict", "tolerance", "command")


def _verdict(row) -> str:
    return {True: "holds", False: "differs", None: "undecided"}[row["holds"]]


def summary(rows) -> str:
    """'9 of 11 statements hold; differ: a, b; undecided: c'."""
    failed = [r["id"] for r in rows if r["holds"] is False]
    open_ = [r["id"] for r in rows if r["holds"] is None]
    return (f"{sum(r['holds'] is True for r in rows)} of {len(rows)} statements hold"
            + (f"; differ: {', '.join(failed)}" if failed else "") + (f"; undecided: {', '.join(open_)}" if open_ else ""))


def _md_cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def markdown(rows, meta: dict, figures=()) -> str:
    """The report as Markdown: the table, then each figure with its caption, then the run."""
    lines = [f"# {meta.get('title', 'Reproduction report')}", "", summary(rows) + ".", "",
             "| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for r in rows:
        cells = [r["id"], r["statement"], r["measured"], _verdict(r), r["tolerance"], f"`{r['command']}`"]
        lines.append("| " + " | ".join(_md_cell(c) for c in cells) + " |")
    for f in figures:
        lines += ["", f"## {f['title']}", "", f"The paper: {f['caption']}", "", f"![{f['title']}]({Path(f['path']).name})"]
    lines += ["", "## The run", ""] + [f"- {k}: {v}" for k, v in meta.items() if k != "title"]
    return "\n".join(lines) + "\n"


def _data_uri(path) -> str:
    return "data:image/png;base64," + base64.b64encode(Path(path).read_bytes()).decode("ascii")


def html_page(rows, meta: dict, figures=()) -> str:
    """The report as one HTML page, its images embedded (it opens anywhere, alone)."""
    esc = html.escape
    body = [f"<h1>{esc(meta.get('title', 'Reproduction report'))}</h1>", f"<p id='summary'>{esc(summary(rows))}.</p>",
            "<table id='statements'><thead><tr>" + "".join(f"<th>{c}</th>" for c in COLUMNS) + "</tr></thead><tbody>"]
    for r in rows:
        cls = _verdict(r)
        cells = [r["id"], r["statement"], r["measured"], _verdict(r), r["tolerance"], f"<code>{esc(r['command'])}</code>"]
        body.append(f"<tr class='{cls}'>" + "".join(f"<td>{c if i == 5 else esc(str(c))}</td>" for i, c in enumerate(cells))
                    + "</tr>")
    body.append("</tbody></table>")
    for f in figures:
        body.append(f"<h2>{esc(f['title'])}</h2><p>The paper: {esc(f['caption'])}</p>"
                    f"<img alt='{esc(f['title'])}' src='{_data_uri(f['path'])}'>")
    body.append("<h2>The run</h2><ul>" + "".join(f"<li>{esc(k)}: {esc(str(v))}</li>" for k, v in meta.items()
                                                if k != "title") + "</ul>")
    style = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto}table{border-collapse:collapse}"
             "td,th{border:1px solid #bbb;padding:4px 6px;font-size:13px;vertical-align:top}"
             "tr.differs td:nth-child(4){color:#b00000;font-weight:bold}tr.holds td:nth-child(4){color:#006400}"
             "tr.undecided td:nth-child(4){color:#a06000;font-style:italic}"
             "img{max-width:100%}code{font-size:12px}")
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{esc(meta.get('title', 'report'))}</title>"
            f"<style>{style}</style></head><body>{''.join(body)}<script>{CHECK_SCRIPT}</script></body></html>\n")


#: what the page says of itself once loaded, as attributes of its body (a browser test reads
#: them): its images, how many of them loaded, and the rows of its table
CHECK_SCRIPT = ("window.addEventListener('load', () => { const imgs = [...document.images];"
                "document.body.setAttribute('data-images', imgs.length);"
                "document.body.setAttribute('data-images-loaded', imgs.filter(i => i.complete && i.naturalWidth > 0)"
                ".length);"
                "document.body.setAttribute('data-rows', document.querySelectorAll('#statements tbody tr').length); });")


def browser() -> str | None:
    """A headless Chromium on this machine (chromium, chromium-browser or google-chrome), or None."""
    import shutil

    return next((p for p in map(shutil.which, ("chromium", "chromium-browser", "google-chrome")) if p), None)


def open_in_browser(page, screenshot=None, width: int = 1200, height: int = 1600) -> dict:
    """Load ``page`` in headless Chromium and return what it says of itself once loaded
    (images, images_loaded, rows); with ``screenshot``, also write a PNG of it there.
    RuntimeError if there is no browser or it fails."""
    import re
    import subprocess

    exe = browser()
    if exe is None:
        raise RuntimeError("no Chromium on this machine (Debian: apt-get install chromium)")
    url = Path(page).resolve().as_uri()
    base = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--virtual-time-budget=5000"]
    done = subprocess.run(base + ["--dump-dom", url], capture_output=True, text=True, timeout=120)
    found = re.search(r"<body([^>]*)>", done.stdout)
    if done.returncode != 0 or found is None:
        raise RuntimeError(f"Chromium could not render {page}: {done.stderr.strip()[-300:]}")
    attrs = dict(re.findall(r'data-([a-z-]+)="(\d+)"', found.group(1)))
    if screenshot is not None:
        subprocess.run(base + [f"--screenshot={Path(screenshot).resolve()}", f"--window-size={width},{height}", url],
                       capture_output=True, timeout=120, check=True)
    return {"images": int(attrs.get("images", -1)), "images_loaded": int(attrs.get("images-loaded", -1)),
            "rows": int(attrs.get("rows", -1))}


def write_report(out, rows, meta: dict, figures=()) -> Path:
    """report.md, report.html and report.json in ``out``; returns report.html's path."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "report.md").write_text(markdown(rows, meta, figures))
    (out / "report.html").write_text(html_page(rows, meta, figures))
    (out / "report.json").write_text(json.dumps({"rows": list(rows), "meta": meta,
                                                 "figures": [dict(f, path=str(f["path"])) for f in figures]},
                                                indent=1, default=str))
    return out / "report.html"


def load_report(folder) -> dict:
    """A report's report.json (ValueError naming the folder if there is none)."""
    path = Path(folder) / "report.json"
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ValueError(f"{str(folder)!r} holds no report (report.json: {exc})") from None


def compare(a: dict, b: dict) -> list[dict]:
    """Two reports' rows side by side, by statement id (in a's order, then b's own): both
    measurements and verdicts, and ``differs`` where the verdicts are not the same (or a
    statement is in one report only)."""
    rows_a, rows_b = {r["id"]: r for r in a["rows"]}, {r["id"]: r for r in b["rows"]}
    out = []
    for i in [*rows_a, *(i for i in rows_b if i not in rows_a)]:
        ra, rb = rows_a.get(i), rows_b.get(i)
        va = None if ra is None else _verdict(ra)
        vb = None if rb is None else _verdict(rb)
        out.append({"id": i, "statement": (ra or rb)["statement"], "measured_a": "" if ra is None else ra["measured"],
                    "verdict_a": va or "absent", "measured_b": "" if rb is None else rb["measured"],
                    "verdict_b": vb or "absent", "differs": va != vb})
    return out


def write_comparison(out, rows, label_a: str, label_b: str) -> Path:
    """compare.md: the side-by-side table, the statements whose verdict differs marked."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    changed = [r["id"] for r in rows if r["differs"]]
    lines = [f"# {label_a} against {label_b}", "",
             f"{len(changed)} of {len(rows)} verdicts differ" + (f": {', '.join(changed)}" if changed else "") + ".", "",
             f"| id | statement | {label_a} | verdict | {label_b} | verdict | differs |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        cells = [r["id"], r["statement"], r["measured_a"], r["verdict_a"], r["measured_b"], r["verdict_b"],
                 "**differs**" if r["differs"] else ""]
        lines.append("| " + " | ".join(_md_cell(c) for c in cells) + " |")
    (out / "compare.md").write_text("\n".join(lines) + "\n")
    return out / "compare.md"
