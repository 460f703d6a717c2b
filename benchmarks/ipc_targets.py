"""Check issue 21's "done when" targets on ``bench_ipc.py --json`` results.

Usage: ``python benchmarks/ipc_targets.py RESULTS.json [MORE.json ...]`` (later files override
earlier ones per domain). Prints one line per domain and target, then the totals:

- classical, labelled: P >= 0.95, R >= 0.98, valid plans = the true domain's;
- numeric, labelled: valid plans >= 7/8 of the true domain's, no invalid plan;
- effects mode: a domain counts as realisable when every test problem got an imagined plan and
  each was realisable in the true domain (``found`` also counts a domain whose plans found were
  all realisable); target: 90 % of the domains;
- speed: ``cdi-learn-ops`` end to end against SAM's (or N-SAM's) learner call, per domain.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any


def _valid(res: dict[str, Any]) -> tuple[int, int]:
    statuses = [s for s, _, _ in res.get("solving", [])]
    return statuses.count("valid"), statuses.count("invalid")


def main(paths: list[str]) -> int:
    rows: dict[str, dict[str, Any]] = {}
    for p in paths:
        for row in json.loads(Path(p).read_text()):
            rows[row["domain"]] = row
    tally: dict[str, list[bool]] = {}
    for name, row in rows.items():
        kind, cdi = row["kind"], row.get("cdi", {})
        ceiling = _valid(row["true"])[0]
        valid, invalid = _valid(cdi)
        if "syntax" in cdi:
            p, r = cdi["syntax"]["all"]
            if kind == "classical":
                ok = p >= 0.95 and r >= 0.98 and valid == ceiling
                tally.setdefault("classical labelled", []).append(ok)
                print(f"{name:20} classical P {p:.2f} R {r:.2f} valid {valid}/{ceiling}: {ok}")
            else:
                ok = valid * 8 >= 7 * ceiling and invalid == 0
                tally.setdefault("numeric labelled", []).append(ok)
                print(f"{name:20} numeric valid {valid}/{ceiling} invalid {invalid}: {ok}")
        plans = [p[0] for p in row.get("effects", {}).get("plans", [])]
        if plans:
            every = all(s == "realisable" for s in plans)
            found = [s for s in plans if s in ("realisable", "unrealisable")]
            loose = bool(found) and all(s == "realisable" for s in found)
            tally.setdefault("effects realisable", []).append(every)
            tally.setdefault("effects realisable (plans found)", []).append(loose)
            print(f"{name:20} effects {plans.count('realisable')}/{len(plans)}: {every}")
        other = row.get("sam") or row.get("nsam") or {}
        theirs = other.get("learn_s", other.get("seconds"))
        if "cli_wall" in cdi and theirs is not None:
            faster = cdi["cli_wall"] < theirs
            tally.setdefault("speed (cdi end to end < their learner call)", []).append(faster)
            print(f"{name:20} speed cdi {cdi['cli_wall']:.2f} s, theirs {theirs:.2f} s: {faster}")
    print()
    for target, oks in tally.items():
        print(f"{target}: {sum(oks)}/{len(oks)} domains")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
