"""Exit 1 unless two runs (or two campaign output folders) have the same figures, case by case.

CI flies the main job, a surrogate run and a campaign from the editable checkout and again from the
installed wheel in an empty folder; the wheel must carry everything, so the figures must agree.
"""

import json
import math
import sys
from pathlib import Path

FIGURES = ("e_max_deg", "u_max_deg", "final_error_deg", "p_max_deg_s", "diverged")


def summaries(folder: Path) -> dict:
    if (folder / "summary.json").is_file() and not (folder / "cases").is_dir():
        return {".": json.loads((folder / "summary.json").read_text())}
    return {p.parent.name: json.loads(p.read_text()) for p in sorted((folder / "cases").glob("*/summary.json"))}


def same(a, b) -> bool:
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)
    return a == b


def main(left: str, right: str) -> int:
    a, b = summaries(Path(left)), summaries(Path(right))
    if not a or set(a) != set(b):
        print(f"{left} and {right} hold different runs: {sorted(a)} against {sorted(b)}")
        return 1
    bad = [(case, key) for case in a for key in FIGURES if not same(a[case].get(key), b[case].get(key))]
    for case, key in bad:
        print(f"{case}: {key} {a[case].get(key)} != {b[case].get(key)}")
    print(f"{left} ~ {right}: {len(a)} run(s), {'different' if bad else 'same figures'}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
