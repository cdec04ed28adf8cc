"""Stepping stones as in the paper's table (ALLSTEPS' settings, Xie et al. 2020).

Each step places the next stone from the previous one by a distance ``d`` (m, centre to centre),
a pitch ``Θ`` (height change, Δz = d sin Θ) and a yaw ``Φ`` (heading change); see
:mod:`freemotion.physics.stones`. The settings of the table:

================  ==============================================================
flat              every step Θ = 0, with Φ = 0 or Φ = 20°
single-step       flat steps except one (the third) with Θ = ±50°, Φ = 0
continuous-step   every step Θ = ±50°, Φ = 0 (a staircase)
spiral            every step Θ = ±30°, Φ = 20° (a spiral staircase)
================  ==============================================================

For each setting ``d`` is swept upward; each ``d`` is run ``runs`` times (seeds 0 …); a run
succeeds when every stone is reached by a foot and the character never falls
(:func:`freemotion.tasks.metrics.stepping_metrics`). The table reports, as ALLSTEPS and the
paper do, the largest ``d`` that succeeded in all runs and the largest that succeeded in at
least one. The sweep of a setting stops at the first ``d`` where every run fails (larger gaps
are taken to fail too).

The designer is told the stones' top centres in the task text (agent frame).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from freemotion.body.frames import mj_to_agent
from freemotion.tasks.cases import Case

if TYPE_CHECKING:
    from freemotion.physics.scene import Scene

#: Stones after the start platform in each run.
N_STONES = 5
#: The index of the pitched step in the single-step setting.
SINGLE_STEP_INDEX = 2
#: d sweeps (m): (start, stop, step). The paper's table has multiples of 0.05 m.
PAPER_DISTANCES = (0.4, 1.5, 0.05)
BUILTIN_DISTANCES = (0.4, 1.4, 0.2)
PAPER_RUNS = 5
BUILTIN_RUNS = 2
MAX_KEYFRAMES = 48
INSTRUCTION = "A person walks across the stepping stones"


@dataclass(frozen=True)
class Setting:
    key: str
    group: str
    label: str
    pitch_deg: float
    yaw_deg: float
    pattern: str  # flat | single | continuous | spiral
    allsteps: tuple[float | None, float | None]
    paper: tuple[float | None, float | None]

    def steps(self, d: float, n: int = N_STONES) -> list[list[float]]:
        """``[[d, Θ_deg, Φ_deg], …]`` for the scene."""
        if self.pattern == "single":
            return [[d, self.pitch_deg if k == SINGLE_STEP_INDEX else 0.0, 0.0]
                    for k in range(n)]
        return [[d, self.pitch_deg, self.yaw_deg] for _ in range(n)]


#: The paper's table, in its order, with ALLSTEPS' and the paper's numbers (all-runs, any-run).
SETTINGS: tuple[Setting, ...] = (
    Setting("flat_phi0", "Flat (Θ = 0)", "Φ = 0", 0, 0, "flat", (1.45, 1.50), (1.40, 1.45)),
    Setting("flat_phi20", "Flat (Θ = 0)", "Φ = 20", 0, 20, "flat", (1.35, 1.40), (1.40, 1.40)),
    Setting("single_theta50", "Single-step (Φ = 0)", "Θ = 50", 50, 0, "single", (0.80, 0.80),
            (0.60, 0.75)),
    Setting("single_theta-50", "Single-step (Φ = 0)", "Θ = -50", -50, 0, "single",
            (0.90, 0.95), (1.00, 1.10)),
    Setting("continuous_theta50", "Continuous-step (Φ = 0)", "Θ = 50", 50, 0, "continuous",
            (None, 0.65), (0.50, 0.65)),
    Setting("continuous_theta-50", "Continuous-step (Φ = 0)", "Θ = -50", -50, 0, "continuous",
            (0.65, 0.70), (0.75, 0.85)),
    Setting("spiral_theta30", "Spiral (Φ = 20)", "Θ = 30", 30, 20, "spiral", (0.80, 0.85),
            (0.40, 0.80)),
    Setting("spiral_theta-30", "Spiral (Φ = 20)", "Θ = -30", -30, 20, "spiral", (1.00, 1.10),
            (1.10, 1.30)),
)
SETTING_KEYS = tuple(s.key for s in SETTINGS)


def distances(spec: tuple[float, float, float] | str) -> list[float]:
    """The d values of a sweep: ``(start, stop, step)`` or ``"0.4:1.4:0.2"`` or ``"0.5,0.8"``."""
    if isinstance(spec, str):
        if ":" in spec:
            a, b, c = (float(x) for x in spec.split(":"))
            spec = (a, b, c)
        else:
            return sorted(float(x) for x in spec.split(",") if x.strip())
    a, b, c = spec
    if c <= 0 or b < a or a <= 0:
        raise ValueError(f"a d sweep needs 0 < start <= stop and step > 0, got {spec}")
    n = int(np.floor((b - a) / c + 1e-6)) + 1
    return [round(a + k * c, 3) for k in range(n)]


def task_text(scene: Scene) -> str:
    """The designer's task text: the stones' top centres in the agent frame, in order."""
    tops = [c for k, c in sorted(scene.targets.items(), key=lambda kv: int(kv[0][5:]))
            if k.startswith("stone") and k != "stone0"]
    params = scene.resolved_params()
    size, start = params["stone_size"], params["start_size"]
    listed = ", ".join(f"stone {i + 1} at [" + ", ".join(f"{v:.3f}" for v in mj_to_agent(c)) + "]"
                       for i, c in enumerate(tops))
    return ("Stepping stones: the humanoid stands on a start platform whose top is at y = 0; "
            "there is no floor between the stones. Step on every stone in order, one foot per "
            f"stone, and end with both feet on the last one. The stones are {size[0]:.2f} m long "
            f"and {size[1]:.2f} m wide; their top centres are: {listed}. The start platform "
            f"of {start[0]:.2f} m by {start[1]:.2f} m (along the walking direction by across) "
            "is centred under the humanoid; a lower stone may lie partly under the stone or "
            "platform before it.")


def stepping_case(setting: Setting, d: float, run: int) -> Case:
    """One run of one setting at distance ``d``, named ``flat_phi0_d0.60_r0``."""
    from freemotion.physics.scene import Scene

    scene = Scene("stepping_stones", {"steps": setting.steps(d)})
    return Case(f"{setting.key}_d{d:.2f}_r{run}", INSTRUCTION, setting.key, setting.label,
                task=task_text(scene), scene=scene.to_dict(), seed=run,
                max_keyframes=MAX_KEYFRAMES,
                meta={"setting": setting.key, "d": d, "run": run})


def summarize_setting(rows: list[dict]) -> dict:
    """``max_d_all`` (largest d with every run a success), ``max_d_any`` (largest with at least
    one), the same of the kinematic clips under ``kinematic``, and per d the number of runs and
    successes (tracked and kinematic), from the setting's case rows. The sweep stops at the
    first d where every run fails on the evaluated clip, so the kinematic maxima are within it.
    """
    by_d: dict[float, list[bool]] = {}
    kin_d: dict[float, list[bool]] = {}
    for r in rows:
        done = r.get("status") == "done"
        ev = r.get("evaluation", {})
        d = float(r["meta"]["d"])
        by_d.setdefault(d, []).append(done and bool(ev.get("success")))
        kin_d.setdefault(d, []).append(done and bool(ev.get("kinematic", {}).get("success")))

    def maxima(per: dict[float, list[bool]]) -> dict[str, float | None]:
        return {"max_d_all": max((d for d, v in per.items() if v and all(v)), default=None),
                "max_d_any": max((d for d, v in per.items() if any(v)), default=None)}

    return {**maxima(by_d), "kinematic": maxima(kin_d),
            "per_d": {f"{d:.2f}": {"runs": len(v), "successes": int(sum(v)),
                                   "kinematic_successes": int(sum(kin_d[d]))}
                      for d, v in sorted(by_d.items())}}
