"""The side-by-side comparison with the study: one `Row` per printed number, written as comparison.csv.

`study` is the string the study prints, `ours` the value computed by this run, `rel_diff` =
ours/study - 1 for numbers; a non-numeric value (mode, sign, kind) agrees when equal. A row
`differs` when |rel_diff| > TOLERANCE or the values are not equal; every such row carries a note.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass

TOLERANCE = 0.01
COLUMNS = ("item", "quantity", "study", "ours", "rel_diff", "note")


def _number(s):
    try:
        return float(s)
    except (TypeError, ValueError):
        return None


@dataclass(frozen=True)
class Row:
    """One printed number of the study beside ours; section: the report section that shows it."""

    section: str
    item: str
    quantity: str
    study: str
    ours: float | str
    note: str = ""

    @property
    def numeric(self) -> bool:
        return _number(self.study) is not None and isinstance(self.ours, (int, float))

    @property
    def rel_diff(self) -> float | None:
        """ours/study - 1 (None for a non-numeric value, or a printed 0)."""
        s = _number(self.study)
        if not self.numeric or s == 0:
            return None
        return float(self.ours) / s - 1

    @property
    def variant(self) -> bool:
        """A row that recomputes a printed value another way (to explain a difference), not a new number."""
        return "variant" in self.quantity

    @property
    def within_print(self) -> bool:
        """ours rounds to the printed digits (abs difference at most half a unit of the last digit)."""
        if not self.numeric:
            return False
        digits = len(self.study.split(".")[1]) if "." in self.study else 0
        return abs(float(self.ours) - float(self.study)) <= 0.5 * 10.0 ** -digits * (1 + 1e-9)

    @property
    def differs(self) -> bool:
        if self.numeric:
            r = self.rel_diff
            return abs(float(self.ours)) > 1e-9 if r is None else not abs(r) <= TOLERANCE
        return str(self.ours) != self.study


def ours_text(x) -> str:
    """`ours` for CSV: full precision for numbers."""
    if isinstance(x, float):
        return repr(x) if math.isfinite(x) else "nan"
    return str(x)


def write_csv(path, rows) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(COLUMNS)
        for r in rows:
            rd = r.rel_diff
            w.writerow([r.item, r.quantity, r.study, ours_text(r.ours), "" if rd is None else repr(rd), r.note])


def summary(rows) -> dict:
    """Counts for the report's opening: numeric rows within TOLERANCE, differing rows, equal labels."""
    printed = [r for r in rows if not r.variant]
    num = [r for r in printed if r.numeric]
    lab = [r for r in printed if not r.numeric]
    return {"rows": len(rows), "variants": len(rows) - len(printed), "numbers": len(num),
            "numbers_within": sum(not r.differs for r in num), "numbers_differ": sum(r.differs for r in num),
            "numbers_to_print": sum(r.differs and r.within_print for r in num), "labels": len(lab),
            "labels_equal": sum(not r.differs for r in lab), "labels_differ": sum(r.differs for r in lab)}
