"""The page's tables: every results row, and the pivot configuration x method per kind; both sortable.

Every number cell carries data-field / data-value with the exact value from
the results table (repr of the float) and data-sort with the key the sort
script compares: a number where the cell holds one, so a click sorts 9 before
10 (the text would not), and "" where there is none (sorted last).
"""
from __future__ import annotations

import html

from .model import Report, config_label
from .loader import KIND_NAME, best_budget_rows, fmt_interval, method_sort_key

# Click a column header to sort by it (again: the other way). Static page, no library: a key is the cell's
# data-sort if it has one, else its text; two keys that are both numbers compare as numbers.
SORT_SCRIPT = """
(function () {
  function key(tr, col) {
    var c = tr.cells[col];
    if (!c) return "";
    var k = c.getAttribute("data-sort");
    return k === null ? c.textContent.trim() : k;
  }
  function compare(x, y) {
    if (x === "" || y === "") return (x === "") - (y === "");
    var nx = Number(x), ny = Number(y);
    if (isFinite(nx) && isFinite(ny)) return nx - ny;
    return x < y ? -1 : (x > y ? 1 : 0);
  }
  var tables = document.querySelectorAll("table.sortable");
  for (var t = 0; t < tables.length; t++) (function (table) {
    var head = table.tHead.rows[0], body = table.tBodies[0];
    for (var i = 0; i < head.cells.length; i++) (function (th, col) {
      th.addEventListener("click", function () {
        var asc = th.getAttribute("aria-sort") !== "ascending";
        var rows = Array.prototype.slice.call(body.rows);
        rows.sort(function (a, b) {
          var x = key(a, col), y = key(b, col);
          if (x === "" || y === "") return compare(x, y);  /* blanks last either way */
          return asc ? compare(x, y) : compare(y, x);
        });
        for (var r = 0; r < rows.length; r++) body.appendChild(rows[r]);
        for (var j = 0; j < head.cells.length; j++) head.cells[j].removeAttribute("aria-sort");
        th.setAttribute("aria-sort", asc ? "ascending" : "descending");
      });
    })(head.cells[i], i);
  })(tables[t]);
})();
"""
FLAG_TEXT = {"resolved": "", "unresolved": "not resolved: interval too wide to rank", "unknown": "not stated",
             "broken": "no error value: output not finite"}


def e(s) -> str:
    return html.escape("" if s is None else str(s))


def num(field: str, v, fmt: str = "{:.4g}") -> str:
    if v is None:
        return f'<td class="num" data-field="{field}" data-value="" data-sort="">–</td>'
    return f'<td class="num" data-field="{field}" data-value="{v!r}" data-sort="{v!r}">{e(fmt.format(v))}</td>'


def _f(v):
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def _interval_cell(r, cls: str = "num", attrs: str = "") -> str:
    """The error with its interval as text; the numbers in data-value (error), data-lo, data-hi."""
    a = (f'data-field="error" data-value="{"" if r.error is None else repr(r.error)}" '
         f'data-sort="{"" if r.error is None else repr(r.error)}" '
         f'data-lo="{"" if r.error_lo is None else repr(r.error_lo)}" '
         f'data-hi="{"" if r.error_hi is None else repr(r.error_hi)}"')
    return f'<td class="{cls}" {a}{attrs}>{e(fmt_interval(r.error, r.error_lo, r.error_hi))}</td>'


def _head(cols) -> str:
    return ("<thead><tr>" + "".join(f'<th title="click to sort">{e(c)}</th>' for c in cols) + "</tr></thead>")


def results_table(rep: Report) -> str:
    cols = ["#", "configuration", "kind", "method", "budget", "error [95% interval]", "resolved", "rel. RMS",
            "± s.e.", "noise floor", "RMS / noise", "max rel.", "p95 rel.", "relMSE", "relMSE, noise out", "HDR-FLIP", "method noise", "run time [s]",
            "timed repeats", "how timed", "pre-process [s]", "seed", "region", "reference", "ref. time [s]", "output"]
    out = ['<table id="results" class="sortable">' + _head(cols) + "<tbody>"]
    for r in rep.ds.rows:
        flag = rep.flag(r)
        ratio = r.rel_rms / r.noise_floor if r.rel_rms is not None and r.noise_floor else None
        seed = r.extra.get("seed")
        out.append(
            f'<tr id="row-{r.index + 1}" class="{flag}" data-config="{e(r.config_id)}" data-kind="{e(r.kind)}" '
            f'data-method="{e(r.method)}" data-budget="{e(r.budget)}" data-flag="{e(flag)}">'
            f'<td data-sort="{r.index + 1}">{r.index + 1}</td><td>{e(config_label(rep.ds, r.config_id))}</td>'
            f"<td>{e(r.kind)}</td><td>{e(r.method)}</td>"
            f'<td class="num" data-sort="{e(r.budget if r.budget is not None else "")}">{e(r.budget)} '
            f"{e(r.budget_unit or '')}</td>"
            + _interval_cell(r) + f'<td class="flag">{e(FLAG_TEXT[flag])}</td>'
            + num("rel_rms", r.rel_rms) + num("rel_rms_se", _f(r.extra.get("rel_rms_se")), "{:.2g}")
            + num("noise_floor", r.noise_floor) + num("ratio", ratio, "{:.3g}")
            + num("max_rel", r.max_rel) + num("p95_rel", r.p95_rel)
            + num("rel_mse", _f(r.extra.get("rel_mse")), "{:.3g}") + num("rel_mse_bias", _f(r.extra.get("rel_mse_bias")), "{:.3g}")
            + num("flip", _f(r.extra.get("flip")), "{:.3g}")
            + num("method_noise", _f(r.extra.get("method_noise")))
            + num("wall_time_s", r.wall_time_s) + num("timing_repeats", r.timing_repeats, "{:d}")
            + f"<td>{e(r.timing or '–')}</td>" + num("preprocess_s", r.preprocess_s)
            + f'<td class="num" data-sort="{e(seed if seed is not None else "")}">'
            f"{e(seed if seed is not None else '–')}</td>"
            + f"<td>{e(r.region)}</td><td>{e(r.reference)}</td>" + num("reference_time_s", r.reference_time_s)
            + f"<td>{e(r.output)}</td></tr>")
    out.append("</tbody></table>")
    return "\n".join(out)


def pivot_tables(rep: Report) -> str:
    """Per kind: one row per configuration, one column per method, each cell the method's error at its largest
    budget (that budget in the cell's title and data-budget); italic grey where not resolved."""
    best = best_budget_rows(rep.ds.rows)
    out = []
    for kind in ("psi", "image"):
        rows = [r for r in best if r.kind == kind]
        if not rows:
            continue
        methods = sorted({r.method for r in rows}, key=method_sort_key)
        cells = {(r.config_id, r.method): r for r in rows}
        heads = []
        for m in methods:
            budgets = {(r.budget_unit, r.budget) for r in rows if r.method == m}
            heads.append(f"{m} ({'='.join(map(str, budgets.pop()))})" if len(budgets) == 1 else f"{m} (largest budget)")
        out.append(f'<h3>{e(KIND_NAME[kind])}: error [95% interval] at each method\'s largest budget</h3>'
                   f'<table id="pivot-{kind}" class="sortable pivot">' + _head(["configuration"] + heads) + "<tbody>")
        for cid in dict.fromkeys(r.config_id for r in rows):
            tds = []
            for m in methods:
                r = cells.get((cid, m))
                if r is None:
                    tds.append('<td class="num" data-sort="">–</td>')
                    continue
                flag = rep.flag(r)
                tds.append(_interval_cell(
                    r, "num" + ("" if flag == "resolved" else " unresolved"),
                    f' data-method="{e(m)}" data-budget="{e(r.budget)}" data-flag="{e(flag)}" '
                    f'title="{e(r.budget_unit)}={e(r.budget)}; {e(FLAG_TEXT[flag] or "resolved")}"'))
            out.append(f'<tr data-config="{e(cid)}"><td>{e(config_label(rep.ds, cid))}</td>' + "".join(tds) + "</tr>")
        out.append("</tbody></table>")
    return "\n".join(out)
