"""Table 1 of the paper (tbl:4a): the constants of eq. (23) at kappa = 0.4 and 0.5.

:data:`PUBLISHED_TABLE1` is *data*: the numbers exactly as printed in the paper (strings, so
that the printed number of digits is kept).  They are never used as truth; :func:`table1`
recomputes every entry with :mod:`twistkit.theory.normal_form` and flags each published
value that differs from ours by more than half a unit in its last printed digit.

The published kappa = 0.5 column is headed ``q in [4]`` (one value for all four ``q``); it is
compared with our value for each ``q = 1..4``.
"""

from __future__ import annotations

import csv
import io
import math
from typing import Any

from twistkit.errors import ParameterError
from twistkit.theory.normal_form import coefficients
from twistkit.theory.spectrum import chi1, chi2

__all__ = [
    "PUBLISHED_TABLE1",
    "QUANTITIES",
    "table1",
    "format_table1_text",
    "format_table1_csv",
]

#: The paper's Table 1 as printed (PUBLISHED values, not truth).  Keys: quantity, then
#: (kappa, q) with q = "[4]" for the kappa = 0.5 column.
PUBLISHED_TABLE1: dict[str, dict[tuple[float, str], str]] = {
    "b1q/cos(sigma)": {
        (0.4, "1"): "0.13722", (0.4, "2"): "0.52798", (0.4, "3"): "0.31468",
        (0.4, "4"): "0.46570", (0.5, "[4]"): "0.5",
    },
    "beta1": {
        (0.4, "1"): "0.07400", (0.4, "2"): "0.25258", (0.4, "3"): "0.16495",
        (0.4, "4"): "0.23150", (0.5, "[4]"): "0.25",
    },
    "delta1": {
        (0.4, "1"): "-0.45414", (0.4, "2"): "-0.46902", (0.4, "3"): "-0.35398",
        (0.4, "4"): "-0.38647", (0.5, "[4]"): "-0.5",
    },
    "delta2": {
        (0.4, "1"): "-0.02155", (0.4, "2"): "0.04564", (0.4, "3"): "-0.03042",
        (0.4, "4"): "0.00539", (0.5, "[4]"): "0",
    },
    "rho1": {
        (0.4, "1"): "-0.22707", (0.4, "2"): "-0.23451", (0.4, "3"): "-0.17699",
        (0.4, "4"): "-0.19323", (0.5, "[4]"): "-0.25",
    },
    "rho2": {
        (0.4, "1"): "-0.12616", (0.4, "2"): "-0.20333", (0.4, "3"): "-0.19778",
        (0.4, "4"): "-0.21846", (0.5, "[4]"): "-0.25",
    },
    "(mu2q+b1q)/cos(sigma)": {
        (0.4, "1"): "-0.04309", (0.4, "2"): "0.09127", (0.4, "3"): "-0.06085",
        (0.4, "4"): "0.01077", (0.5, "[4]"): "0",
    },
    "nuq/sin(sigma)": {
        (0.4, "1"): "0.47568", (0.4, "2"): "0.423387", (0.4, "3"): "0.38441",
        (0.4, "4"): "0.38108", (0.5, "[4]"): "0.5",
    },
    "nu2q/sin(sigma)": {
        (0.4, "1"): "0.04309", (0.4, "2"): "-0.09127", (0.4, "3"): "0.06085",
        (0.4, "4"): "-0.01077", (0.5, "[4]"): "0",
    },
}

#: Row order of the table.
QUANTITIES = tuple(PUBLISHED_TABLE1)


def _ours(quantity: str, q: int, kappa: float) -> float:
    """Our value of a Table 1 entry (sigma-free combinations, so sigma = 0 is used)."""
    nf = coefficients(q, kappa, 0.0, 0.0)
    if quantity == "b1q/cos(sigma)":
        return float(chi1(q, q, kappa))
    if quantity == "(mu2q+b1q)/cos(sigma)":
        return float(chi1(2 * q, q, kappa))
    if quantity == "nuq/sin(sigma)":
        return float(chi2(q, q, kappa))
    if quantity == "nu2q/sin(sigma)":
        return float(chi2(2 * q, q, kappa))
    return float(getattr(nf, quantity))


def _decimals(text: str) -> int:
    return len(text.split(".")[1]) if "." in text else 0


def table1(precision: int = 5) -> list[dict[str, Any]]:
    """Every entry of Table 1: the published value beside ours.

    Parameters
    ----------
    precision : int
        Decimals of ``ours_text`` (the rounded value shown by the text/CSV formats),
        ``0 <= precision <= 15``.

    Returns
    -------
    list of dict
        One row per (quantity, kappa, q) with keys ``quantity, kappa, q, published_q,
        published, published_text, ours, ours_text, abs_diff, tolerance, flagged, note``.
        ``tolerance`` is half a unit of the last printed digit; ``flagged`` is
        ``abs_diff > tolerance``.

    Raises
    ------
    ParameterError
        If ``precision`` is not an integer in ``0..15``.

    Examples
    --------
    >>> rows = table1(precision=3)
    >>> len(rows), rows[0]["quantity"]
    (72, 'b1q/cos(sigma)')
    """
    if (isinstance(precision, bool) or not isinstance(precision, int)
            or not 0 <= precision <= 15):
        raise ParameterError("precision", precision, "an integer 0..15")
    rows: list[dict[str, Any]] = []
    for quantity in QUANTITIES:
        for (kappa, qlabel), text in PUBLISHED_TABLE1[quantity].items():
            qs = [1, 2, 3, 4] if qlabel == "[4]" else [int(qlabel)]
            for q in qs:
                ours = _ours(quantity, q, kappa)
                pub = float(text)
                diff = abs(ours - pub)
                tol = 0.5 * 10.0 ** (-_decimals(text)) * (1 + 1e-9)
                flagged = bool(diff > tol)
                note = ""
                if _decimals(text) != 5 and "." in text and _decimals(text) > 5:
                    note = f"printed with {_decimals(text)} decimals (table says 5)"
                if flagged and quantity == "rho2":
                    note = "published rho2 contradicts its printed formula (docs/errata.md)"
                rows.append(
                    {
                        "quantity": quantity,
                        "kappa": kappa,
                        "q": q,
                        "published_q": qlabel,
                        "published": pub,
                        "published_text": text,
                        "ours": ours,
                        "ours_text": f"{ours:.{precision}f}",
                        "abs_diff": diff,
                        "tolerance": tol,
                        "flagged": flagged,
                        "note": note,
                    }
                )
    return rows


_COLUMNS = ("quantity", "kappa", "q", "published_text", "ours_text", "abs_diff", "flagged",
            "note")


def format_table1_text(rows: list[dict[str, Any]]) -> str:
    """A readable table; flagged rows are marked with ``<<``."""
    head = f"{'quantity':<22} {'kappa':>5} {'q':>2} {'published':>10} {'twistkit':>10} " \
           f"{'|diff|':>9}  flag"
    lines = ["Table 1 (tbl:4a): published values (paper) beside twistkit's", head,
             "-" * len(head)]
    for r in rows:
        mark = "<< DIFFERS" if r["flagged"] else ""
        extra = f"  ({r['note']})" if r["note"] else ""
        lines.append(
            f"{r['quantity']:<22} {r['kappa']:>5g} {r['q']:>2d} {r['published_text']:>10} "
            f"{r['ours_text']:>10} {r['abs_diff']:>9.2e}  {mark}{extra}"
        )
    nflag = sum(r["flagged"] for r in rows)
    lines.append(f"{nflag} of {len(rows)} entries differ by more than half a unit of the "
                 "last printed digit")
    return "\n".join(lines) + "\n"


def format_table1_csv(rows: list[dict[str, Any]]) -> str:
    """CSV with full-precision values."""
    buf = io.StringIO()
    cols = ["quantity", "kappa", "q", "published_q", "published_text", "published", "ours",
            "abs_diff", "tolerance", "flagged", "note"]
    w = csv.DictWriter(buf, fieldnames=cols, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (repr(v) if isinstance(v, float) and math.isfinite(v) else v)
                    for k, v in r.items()})
    return buf.getvalue()
