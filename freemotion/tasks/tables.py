"""``table.json`` and ``table.md`` of a task run, in the paper's layout with our numbers.

The paper's own numbers are printed beside ours for reference (its user-study preferences, its
HSI and stepping-stone tables). Synthesis and style transfer are judged by a user study in the
paper; their tables give what a run measures (status, keyframes, duration, tracking) and
``freemotion compare`` builds the study's page. Every table ends with the per-case plausibility
metrics of the kinematic and the tracked clip.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from freemotion.tasks.hsi import HSI_TASKS
from freemotion.tasks.stepping import SETTINGS, summarize_setting
from freemotion.tasks.synthesis import HUMANACT12, OLYMPIC_SPORTS, STYLE_ACTIONS, STYLE_PHRASES

#: The paper's user-study preference for FreeMotion (%), per case label.
PAPER_HUMANACT12 = dict(zip((a.replace("_", " ") for a in HUMANACT12),
                            (36, 68, 38, 56, 40, 42, 26, 48, 40, 38, 60, 66), strict=True))
PAPER_OLYMPIC = dict(zip(OLYMPIC_SPORTS, (82, 82, 84, 90, 84, 84, 80, 88, 94, 82, 66, 90, 94, 88,
                                          68, 86, 86, 80, 94, 40, 48, 68), strict=True))
PAPER_STYLE = {"happy": 52.00, "proud": 58.00, "angry": 51.33, "childlike": 42.00,
               "depressed": 68.00, "drunk": 79.33, "old": 54.67, "heavy": 64.00}
#: The paper's HSI row for FreeMotion (success %, contact error m).
PAPER_HSI = {"sit": (95.0, 0.066), "lie": (60.0, 0.224), "reach": (95.0, 0.012)}


def _f(v: Any, digits: int = 1) -> str:
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, float)):
        return f"{v:.{digits}f}"
    return str(v)


def _status(row: dict) -> str:
    if row.get("status") == "done":
        return "done"
    return f"{row.get('status')}: {row.get('reason', '')}"


def _mean(values: list[float | None]) -> float | None:
    vals = [v for v in values if v is not None]
    return float(np.mean(vals)) if vals else None


def _pl(row: dict, clip: str) -> str:
    p = row.get("plausibility", {}).get(clip)
    if not p:
        return "—"
    return " / ".join(_f(p.get(k)) for k in ("penetration_mm", "float_mm", "skating_mm"))


def plausibility_table(rows: list[dict]) -> list[str]:
    lines = ["", "## Plausibility per case", "",
             "Penetration / float / skating (mm; against the ground plane z = 0, so on stones and "
             "furniture the float column counts the height of what is stood or sat on).", "",
             "| case | status | kinematic | tracked | tracking | MPJPE (mm) |",
             "| --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        tr = r.get("tracking", {})
        lines.append(f"| {r['name']} | {_status(r)} | {_pl(r, 'kinematic')} | {_pl(r, 'tracked')} "
                     f"| {_f(tr.get('success')) if tr else '—'} | {_f(tr.get('mpjpe_mm'), 0)} |")
    return lines


def _counts(rows: list[dict]) -> dict:
    return {s: sum(1 for r in rows if r.get("status") == s) for s in ("done", "skipped", "failed")}


def _plaus_means(rows: list[dict]) -> dict:
    out = {}
    for clip in ("kinematic", "tracked"):
        vals = [r["plausibility"][clip] for r in rows
                if r.get("status") == "done" and clip in r.get("plausibility", {})]
        if vals:
            out[clip] = {k: _mean([v.get(k) for v in vals])
                         for k in ("penetration_mm", "float_mm", "skating_mm", "skating_ratio")}
    return out


def _header(title: str, info: dict, rows: list[dict]) -> list[str]:
    c = _counts(rows)
    return [f"# {title}", "",
            f"model: `{info.get('llm')}` · tracker: `{info.get('tracker')}`"
            + (f" · ablation: `{info['ablation']}`" if info.get("ablation") else "")
            + f" · cases: {len(rows)} (done {c['done']}, skipped {c['skipped']}, "
              f"failed {c['failed']}) · run time of the cases {_f(info.get('case_wall_s'), 0)} s "
              f"(this call {_f(info.get('wall_s'), 0)} s)", ""]


def _case_line(r: dict, paper: float | None, key: str = "label") -> str:
    tr = r.get("tracking", {})
    b = r.get("builtin", {})
    motion = b.get("motion", "—") + (f" ({b['style']})" if b.get("style") not in (None, "neutral")
                                     else "")
    return (f"| {r[key]} | {_status(r)} | {motion} | {r.get('keyframes', '—')} | "
            f"{_f(r.get('duration_s'))} | {_f(tr.get('success')) if tr else '—'} | "
            f"{_pl(r, 'kinematic')} | {_pl(r, 'tracked')} | {_f(paper, 0)} |")


_CASE_HEAD = ["| case | status | builtin motion | keyframes | duration (s) | tracked ok | "
              "kinematic pen/float/skate (mm) | tracked pen/float/skate (mm) | paper: Ours (%) |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]


def synthesis_table(rows: list[dict], info: dict) -> tuple[dict, str]:
    data = {"task": "synthesis", **info, "counts": _counts(rows),
            "plausibility_mean": _plaus_means(rows), "rows": rows}
    md = _header("Motion synthesis", info, rows)
    md += ["The paper measures this task by a user study (side-by-side videos; build the page "
           "with `freemotion compare DIR_A DIR_B`). Its preference for FreeMotion is the last "
           "column.", "", "## HumanAct12", ""] + _CASE_HEAD
    md += [_case_line(r, PAPER_HUMANACT12.get(r["label"])) for r in rows
           if r["group"] == "humanact12"]
    md += ["", "## Olympic sports", ""] + _CASE_HEAD
    md += [_case_line(r, PAPER_OLYMPIC.get(r["label"])) for r in rows if r["group"] == "olympic"]
    md += plausibility_table(rows)
    return data, "\n".join(md) + "\n"


def style_table(rows: list[dict], info: dict) -> tuple[dict, str]:
    data = {"task": "style", **info, "counts": _counts(rows),
            "plausibility_mean": _plaus_means(rows), "rows": rows}
    md = _header("Style transfer", info, rows)
    md += ["Per style and action: status, tracked ok, skating of the tracked clip (mm; of the "
           "kinematic clip without tracking). The paper's user-study preference for FreeMotion "
           "is the last column.", "",
           "| style | " + " | ".join(STYLE_ACTIONS) + " | paper: Ours (%) |",
           "| --- | " + " | ".join("---" for _ in STYLE_ACTIONS) + " | --- |"]
    by = {(r["group"], r["label"]): r for r in rows}
    for s in STYLE_PHRASES:
        cells = []
        for a in STYLE_ACTIONS:
            r = by.get((a, s))
            if r is None:
                cells.append("not run")
            elif r.get("status") != "done":
                cells.append(r.get("status", "?"))
            else:
                p = r.get("plausibility", {})
                clip = p.get("tracked") or p.get("kinematic") or {}
                ok = r.get("tracking", {}).get("success")
                status = "tracked" if ok else "kinematic" if ok is None else "track failed"
                cells.append(f"{status}, "
                             f"skate {_f(clip.get('skating_mm'))}")
        md.append(f"| {s} | " + " | ".join(cells) + f" | {_f(PAPER_STYLE[s], 2)} |")
    md += ["", "## Cases", ""] + _CASE_HEAD
    md += [_case_line(r, None, "name") for r in rows]
    md += plausibility_table(rows)
    return data, "\n".join(md) + "\n"


def hsi_summary(rows: list[dict]) -> dict:
    """Per task and overall: ``success_rate`` (fraction of the trials, a failed run counts as a
    failure), ``contact_error_m`` and ``joint_distance_m`` (means over the runs that produced
    a clip; see :func:`~freemotion.tasks.metrics.contact_metrics`), the same on the
    kinematic clips, counts and mean plausibility."""
    out: dict[str, Any] = {}
    for key, t in HSI_TASKS.items():
        mine = [r for r in rows if r["group"] == key]
        if not mine:
            continue
        done = [r for r in mine if r.get("status") == "done" and "evaluation" in r]
        ev = [r["evaluation"] for r in done]
        out[key] = {
            "label": t.label, "joint": t.joint, "trials": len(mine), "runs_done": len(done),
            "clip": ev[0]["clip"] if ev else None,
            "success_rate": sum(bool(e["success"]) for e in ev) / len(mine),
            "contact_error_m": _mean([e["contact_error_m"] for e in ev]),
            "joint_distance_m": _mean([e.get("joint_distance_m") for e in ev]),
            "kinematic": {
                "success_rate": sum(bool(e["kinematic"]["success"]) for e in ev) / len(mine),
                "contact_error_m": _mean([e["kinematic"]["contact_error_m"] for e in ev]),
                "joint_distance_m": _mean([e["kinematic"].get("joint_distance_m")
                                           for e in ev])},
            "plausibility_mean": _plaus_means(mine)}
    per = [v for v in out.values()]
    total = sum(v["trials"] for v in per)
    ev_all = [r["evaluation"] for r in rows if r.get("status") == "done" and "evaluation" in r]
    out["overall"] = {
        "trials": total,
        "success_rate": (sum(bool(e["success"]) for e in ev_all) / total) if total else None,
        "contact_error_m": _mean([e["contact_error_m"] for e in ev_all])}
    return out


def hsi_table(rows: list[dict], info: dict) -> tuple[dict, str]:
    summary = hsi_summary(rows)
    data = {"task": "hsi", **info, "tasks": {k: v for k, v in summary.items() if k != "overall"},
            "overall": summary["overall"], "counts": _counts(rows), "rows": rows}
    keys = [k for k in HSI_TASKS if k in summary]
    md = _header("Human-scene interaction", info, rows)
    clip = next((summary[k]["clip"] for k in keys if summary[k]["clip"]), None)
    md += [f"Success: the target joint within 20 cm of the target point at the end of the motion "
           f"(paper); contact error (CE): the distance from the point to that joint's body "
           f"surface (m; the joint's centre lies inside the body, see docs/tasks.md); joint: the "
           f"distance from the joint's centre (m). Our numbers are measured on the "
           f"**{clip or '—'}** clip"
           + (" (`--tracker none`)" if clip == "kinematic" else
              " (`motion_tracked.npz`; a run whose tracking failed counts as a failure)")
           + "; the kinematic row is the interpolated keyframes.", "",
           "| Methods | " + " | ".join(f"SR {HSI_TASKS[k].label} (%)" for k in keys) + " | "
           + " | ".join(f"CE {HSI_TASKS[k].label}" for k in keys) + " |",
           "| --- |" + " --- |" * (2 * len(keys))]
    md.append("| FreeMotion (paper, GPT-4V) | " + " | ".join(_f(PAPER_HSI[k][0]) for k in keys)
              + " | " + " | ".join(_f(PAPER_HSI[k][1], 3) for k in keys) + " |")
    md.append(f"| Ours ({info.get('llm')}, {clip}) | "
              + " | ".join(_f(100 * summary[k]["success_rate"]) for k in keys) + " | "
              + " | ".join(_f(summary[k]["contact_error_m"], 3) for k in keys) + " |")
    if clip == "tracked":
        md.append(f"| Ours ({info.get('llm')}, kinematic) | "
                  + " | ".join(_f(100 * summary[k]["kinematic"]["success_rate"]) for k in keys)
                  + " | " + " | ".join(_f(summary[k]["kinematic"]["contact_error_m"], 3)
                                       for k in keys) + " |")
    o = summary["overall"]
    rate = 100 * o["success_rate"] if o["success_rate"] is not None else None
    md += ["", f"Overall: success rate {_f(rate)} %, "
           f"contact error {_f(o['contact_error_m'], 3)} m over {o['trials']} trials.", "",
           "## Trials", "", "| trial | object | start (m) | status | contact error (m) | joint (m) "
           "| success | kinematic error (m) | kinematic joint (m) | compute (s) |",
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        e = r.get("evaluation", {})
        m = r.get("meta", {})
        md.append(f"| {r['name']} | {m.get('target_name')} | {_f(m.get('start_distance_m'), 2)} | "
                  f"{_status(r)} | {_f(e.get('contact_error_m'), 3)} | "
                  f"{_f(e.get('joint_distance_m'), 3)} | {_f(e.get('success'))} | "
                  f"{_f(e.get('kinematic', {}).get('contact_error_m'), 3)} | "
                  f"{_f(e.get('kinematic', {}).get('joint_distance_m'), 3)} | "
                  f"{_f(r.get('compute_s', r.get('wall_s')))} |")
    md += plausibility_table(rows)
    return data, "\n".join(md) + "\n"


def stepping_table(rows: list[dict], info: dict) -> tuple[dict, str]:
    settings = {}
    for s in SETTINGS:
        mine = [r for r in rows if r["group"] == s.key]
        if mine:
            settings[s.key] = {"group": s.group, "label": s.label, "pitch_deg": s.pitch_deg,
                               "yaw_deg": s.yaw_deg, **summarize_setting(mine),
                               "paper": list(s.paper), "allsteps": list(s.allsteps),
                               "plausibility_mean": _plaus_means(mine)}
    data = {"task": "stepping-stones", **info, "settings": settings, "counts": _counts(rows),
            "rows": rows}

    def pair(p: Sequence[float | None]) -> str:
        return ", ".join("—" if v is None else f"{v:.2f}" for v in p)

    md = _header("Stepping stones", info, rows)
    # Without a tracker the evaluated clip is the kinematic one: one column, not two alike.
    tracked = info.get("tracker") != "none"
    clip = "tracked" if tracked else "kinematic"
    beside = " and on the kinematic one" if tracked else ""
    ours = [clip, "kinematic"] if tracked else [clip]
    md += ["Per setting: the largest d (m) that succeeded in all runs, and in at least one "
           f"(success: every stone reached by a foot and no fall), on the {clip} clip{beside} "
           f"(within the d swept, which stops where every run fails on the {clip} clip).", "",
           "| Task parameter | ALLSTEPS (paper) | FreeMotion (paper) | "
           + " | ".join(f"Ours ({c})" for c in ours) + " |",
           "|" + " --- |" * (3 + len(ours))]
    group = None
    for s in SETTINGS:
        if s.key not in settings:
            continue
        if s.group != group:
            md.append(f"| *{s.group}* |" + " |" * (2 + len(ours)))
            group = s.group
        v = settings[s.key]
        values = [v, v["kinematic"]][:len(ours)]
        md.append(f"| &nbsp;&nbsp;{s.label} | {pair(s.allsteps)} | {pair(s.paper)} | "
                  + " | ".join(pair((x["max_d_all"], x["max_d_any"])) for x in values) + " |")
    md += ["", "## Successes per d", "", "| setting | " + "d: successes / runs |", "| --- | --- |"]
    for k, v in settings.items():
        md.append(f"| {k} | " + ", ".join(f"{d}: {x['successes']}/{x['runs']}"
                                          for d, x in v["per_d"].items()) + " |")
    md += ["", "## Runs", "", "| run | seed | status | stones reached | fell | success "
           "| kinematic success | compute (s) |",
           "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        e = r.get("evaluation", {})
        md.append(f"| {r['name']} | {r.get('meta', {}).get('run', '—')} | {_status(r)} | "
                  f"{e.get('stones_reached', '—')}/{e.get('n_stones', '—')} | "
                  f"{_f(e.get('fell'))} | {_f(e.get('success'))} | "
                  f"{_f(e.get('kinematic', {}).get('success'))} | "
                  f"{_f(r.get('compute_s', r.get('wall_s')))} |")
    md += plausibility_table(rows)
    return data, "\n".join(md) + "\n"


TABLES = {"synthesis": synthesis_table, "style": style_table, "hsi": hsi_table,
          "stepping-stones": stepping_table}
