#!/usr/bin/env python3
"""The data-set comparison tables of docs/sil-vs-hitl.md, from measured files only.

    benches/dataset-px4-table.py BUILTIN/results.json PX4/results.json [RFLYSAT]

BUILTIN: `rflysat run campaigns/rflysimsafe-dataset.yaml`; PX4: `rflysat run
campaigns/rflysimsafe-dataset-px4.yaml --px4 ../shared/px4-sitl`. The data set's own SITL and
HITL outcomes come from `rflysat assess ../shared/data/rflysimsafe/{SITL,HITL}/STxxx --json`
(RFLYSAT, default target/release/rflysat). Prints two Markdown tables and the agreement counts.
"""
import json
import pathlib
import subprocess
import sys


def cases(path):
    return {c["id"]: c for c in json.load(open(path))["cases"]}


def truth(rflysat, kind, case_id):
    folder = pathlib.Path(__file__).resolve().parent.parent / ".." / "shared" / "data" / "rflysimsafe" / kind / case_id
    out = subprocess.run([rflysat, "assess", str(folder), "--json"], capture_output=True, text=True)
    if out.returncode != 0:
        return None
    return json.loads(out.stdout)


def fall(c):
    if c is None or c.get("is_fall") is None:
        return "–"
    return "fall" if c["is_fall"] else "no fall"


def num(x, fmt="{:.2f}"):
    return "–" if x is None else fmt.format(x)


def main():
    builtin, px4 = cases(sys.argv[1]), cases(sys.argv[2])
    rflysat = sys.argv[3] if len(sys.argv) > 3 else "target/release/rflysat"
    ids = sorted(builtin)
    print("| case | data set SITL | data set HITL | built-in (SIL) | PX4 SITL in rflysat |")
    print("|---|---|---|---|---|")
    agree = {"builtin": [0, 0], "px4": [0, 0]}
    for i in ids:
        s, h = truth(rflysat, "SITL", i), truth(rflysat, "HITL", i)
        b, p = builtin[i], px4.get(i)
        pv = fall(p) if p is None or p.get("verdict") not in ("error", "rig-error") else p["verdict"]
        print(f"| {i} | {fall(s)} | {fall(h)} | {fall(b)} | {pv} |")
        for name, c in (("builtin", b), ("px4", p)):
            if c is not None and c.get("is_fall") is not None:
                agree[name][0] += c["is_fall"] == s["is_fall"]
                agree[name][1] += c["is_fall"] == h["is_fall"]
    n = len(ids)
    for name in ("builtin", "px4"):
        print(f"\n{name}: agrees with the data set's SITL in {agree[name][0]}/{n}, with its HITL in {agree[name][1]}/{n}")
    print()
    print("| case | built-in: fall / fall time after injection s / FallVel m/s / status / score | PX4: fall / fall time s / FallVel m/s / status / score |")
    print("|---|---|---|")
    for i in ids:
        row = []
        for c in (builtin[i], px4.get(i)):
            if c is None or c.get("is_fall") is None:
                row.append(c["verdict"] if c else "–")
                continue
            row.append(
                " / ".join(
                    [
                        "yes" if c["is_fall"] else "no",
                        num(c.get("fall_time_since_injection_s")),
                        num(c.get("fall_vel_mps")),
                        c.get("status_after_fault") or "–",
                        num(c.get("safety_score"), "{:.3f}"),
                    ]
                )
            )
        print(f"| {i} | {row[0]} | {row[1]} |")


if __name__ == "__main__":
    main()
