#!/usr/bin/env python3
"""Prints the Table-1-style markdown tables of docs/results.md from the
reports that scripts/study-report.sh writes:

    scripts/study-table.py results/study-td3/report results/study-td3/report-curve

The first folder gives the final scores, the second the whole-curve
improvement column. Rows: per task, the baseline first, then the variants;
then the average over tasks; then the CPU time per run."""
import csv
import sys


def rows(folder):
    with open(f"{folder}/report.csv", newline="") as f:
        return list(csv.DictReader(f))


def pct(x):
    return f"{float(x):.1f}%" if x not in ("", None) else "n/a"


def num(x):
    v = float(x)
    return f"{v:.0f}" if abs(v) >= 1000 else f"{v:.1f}"


def est(r, col, digits):
    """"x [lo, hi]" of a report.csv estimate, or n/a."""
    if not r.get(col):
        return "n/a"
    f = f"{{:.{digits}f}}"
    return (f"{f.format(float(r[col]))} [{f.format(float(r[col + '_lo']))}, "
            f"{f.format(float(r[col + '_hi']))}]")


def main():
    final, curve = rows(sys.argv[1]), rows(sys.argv[2])
    key = lambda r: (r["task"], r["algorithm"], r["critic_sampler"], r["actor_sampler"])
    whole = {key(r): r for r in curve}
    order = {"same": 0, "vmf-uncertainty": 1, "vmf-rank": 2}
    per_task = [r for r in final if r["task"] != "(average)"]
    per_task.sort(key=lambda r: (r["task"], r["algorithm"], r["critic_sampler"],
                                 order.get(r["actor_sampler"], 9)))
    print("| task | algorithm | critic batches | actor batches | seeds | final return (mean ± sd) "
          "| vs baseline | 95% interval | better in | IQM [95% CI] | P(> baseline) [95% CI] "
          "| whole curve vs baseline | CPU vs baseline |")
    print("|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in per_task:
        base = r["note"] == "baseline"
        score = num(r["final_mean"]) + (f" ± {num(r['final_std'])}" if int(r["seeds"]) > 1 else "")
        interval = (f"[{pct(r['improvement_lo_pct'])}, {pct(r['improvement_hi_pct'])}]"
                    if r["improvement_lo_pct"] else ("-" if base else "n/a"))
        better = (f"{100 * float(r['share_better']):.0f}%" if r["share_better"]
                  else ("-" if base else "n/a"))
        w = whole.get(key(r))
        wc = "-" if base else (pct(w["improvement_pct"]) if w else "n/a")
        cpu = f"{float(r['cpu_vs_baseline']):.2f}x" if r["cpu_vs_baseline"] else "n/a"
        print(f"| {r['task']} | {r['algorithm']} | `{r['critic_sampler']}` | `{r['actor_sampler']}` "
              f"| {r['seeds']} | {score} | {'100% (baseline)' if base else pct(r['improvement_pct'])} "
              f"| {interval} | {better} | {est(r, 'iqm', 1)} "
              f"| {'-' if base else est(r, 'p_better', 2)} | {wc} | {cpu} |")
    # Average rows: the task names are in `note`, their number in `tasks`.
    avg = [r for r in final if r["task"] == "(average)"]
    if avg:
        print()
        print("| over tasks | algorithm | critic batches | actor batches | tasks "
              "| final: mean improvement | 95% interval | IQM of normalised scores [95% CI] "
              "| P(> baseline) [95% CI] | whole curve |")
        print("|---|---|---|---|---:|---:|---:|---:|---:|---:|")
        for r in avg:
            base = r["actor_sampler"] == "same"
            w = whole.get(key(r))
            interval = (f"[{pct(r['improvement_lo_pct'])}, {pct(r['improvement_hi_pct'])}]"
                        if r["improvement_lo_pct"] else ("-" if base else "n/a"))
            print(f"| | {r['algorithm']} | `{r['critic_sampler']}` | `{r['actor_sampler']}` "
                  f"| {r['tasks']} ({r['note']}) | {pct(r['improvement_pct'])} | {interval} "
                  f"| {est(r, 'iqm', 3)} | {'-' if base else est(r, 'p_better', 2)} "
                  f"| {'-' if base else (pct(w['improvement_pct']) if w else 'n/a')} |")
    print()
    print("| task | algorithm | critic batches | actor batches | CPU per run (100k steps) | vs baseline |")
    print("|---|---|---|---|---:|---:|")
    for r in per_task:
        print(f"| {r['task']} | {r['algorithm']} | `{r['critic_sampler']}` | `{r['actor_sampler']}` "
              f"| {float(r['cpu_s']) / 60:.1f} min | {float(r['cpu_vs_baseline']):.2f}x |")


if __name__ == "__main__":
    main()
