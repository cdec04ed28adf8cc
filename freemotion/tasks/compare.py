"""Side-by-side comparison of two task runs and an offline voting page (the paper's user study).

``compare_runs(A, B, out)`` takes the cases both task folders ran (sub-folders with a
``report.json``), and for each:

* makes sure both runs have a video (``preview.mp4``; rendered from ``motion.npz`` with the
  run's scene when the run was made without previews),
* writes ``out/videos/<case>.mp4``: the two videos next to each other with the prompt above,
* copies the two videos to ``out/videos/<case>_1.mp4`` / ``_2.mp4`` in a per-case random order
  (seeded; the volunteer does not know which run is which),

and writes ``out/index.html``: per case the prompt, the two videos next to each other and radio
buttons; a "Download votes as JSON" button saves ``{"votes": {case: "A" | "B"}, …}`` through a
Blob link. The page needs no server and no network.
"""

from __future__ import annotations

import html
import json
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import numpy.typing as npt

from freemotion.errors import InputError
from freemotion.pipeline.run_folder import REPORT, RunFolder

PREVIEW = "preview.mp4"
VIDEO_PX = 320


class CompareError(InputError):
    """Nothing to compare (no common finished cases) or an unreadable run folder."""


def finished_cases(task_dir: Path) -> dict[str, Path]:
    """Case name → run folder, for every sub-folder that holds a finished run."""
    return {p.name: p for p in sorted(task_dir.iterdir())
            if p.is_dir() and (p / REPORT).exists() and (p / "motion.npz").exists()}


def ensure_video(run: Path, size: int = VIDEO_PX) -> Path:
    """The run's video, rendered from ``motion.npz`` with its scene when it has none."""
    for name in (PREVIEW, "preview.gif"):
        if (run / name).exists():
            return run / name
    from freemotion.motion.clip import Clip
    from freemotion.motion.video import export_video
    from freemotion.render import Renderer

    report = RunFolder(run).read_report()
    parts = report.scene_parts() if report is not None else None
    return export_video(Clip.load(run / "motion.npz"), run / PREVIEW, width=size, height=size,
                        progress=False, renderer=lambda w, h: Renderer(w, h, parts=parts))


def _frames(path: Path) -> list[np.ndarray]:
    import imageio.v3 as iio

    return [np.asarray(f)[..., :3] for f in iio.imiter(path)]


def _caption(text: str, width: int, height: int = 36) -> np.ndarray:
    from PIL import Image, ImageDraw

    img = Image.new("RGB", (width, height), (255, 255, 255))
    ImageDraw.Draw(img).text((8, 10), text[:110], fill=(0, 0, 0))
    return np.asarray(img)


def _data_uri(path: Path) -> str:
    import base64

    kind = "image/gif" if path.suffix == ".gif" else "video/mp4"
    return f"data:{kind};base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def side_by_side(left: Path, right: Path, out: Path, caption: str, fps: float = 20.0) -> Path:
    """One video: ``left`` and ``right`` next to each other, ``caption`` above; the shorter one
    holds its last frame."""
    import imageio.v2 as iio2

    a, b = _frames(left), _frames(right)
    h = max(a[0].shape[0], b[0].shape[0])

    def pad(f: np.ndarray) -> np.ndarray:
        return np.pad(f, ((0, h - f.shape[0]), (0, 0), (0, 0)), constant_values=255)

    n = max(len(a), len(b))
    width = a[0].shape[1] + b[0].shape[1] + 8
    top = _caption(caption, width)
    out.parent.mkdir(parents=True, exist_ok=True)
    gap = np.full((h, 8, 3), 255, dtype=np.uint8)
    frames = [np.vstack([top, np.hstack([pad(a[min(i, len(a) - 1)]), gap,
                                         pad(b[min(i, len(b) - 1)])])]) for i in range(n)]
    even: list[npt.ArrayLike] = [f[: f.shape[0] // 2 * 2, : f.shape[1] // 2 * 2]
                                 for f in frames]  # even sizes for the encoder
    if out.suffix == ".gif":
        iio2.mimsave(out, even, duration=1.0 / fps)
    else:
        iio2.mimsave(out, even, fps=fps, macro_block_size=1)
    return out


_PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>FreeMotion user study</title>
<style>
body {{ font-family: sans-serif; max-width: 1100px; margin: 2em auto; color: #222; }}
.case {{ border-top: 1px solid #ccc; padding: 1em 0; }}
.prompt {{ font-size: 1.15em; margin-bottom: .5em; }}
.pair {{ display: flex; gap: 16px; }}
.pair figure {{ margin: 0; text-align: center; }}
video {{ width: {px}px; height: {px}px; background: #eee; }}
</style></head><body>
<h1>Which motion is better?</h1>
<p>For each prompt, pick the motion that (1) matches the text better and (2) looks more
physically plausible and natural. When done, press the button at the bottom to save your votes
as a JSON file.</p>
{cases}
<p><button id="download">Download votes as JSON</button> <span id="count"></span></p>
<script>
const ORDER = {order};
function votes() {{
  const out = {{}};
  for (const name of Object.keys(ORDER)) {{
    const r = document.querySelector('input[name="' + name + '"]:checked');
    if (r) out[name] = ORDER[name][parseInt(r.value, 10) - 1];
  }}
  return out;
}}
document.addEventListener('change', () => {{
  document.getElementById('count').textContent =
    Object.keys(votes()).length + ' of ' + Object.keys(ORDER).length + ' answered';
}});
document.getElementById('download').addEventListener('click', () => {{
  const data = {{format: 'freemotion.votes/1', runs: {runs}, votes: votes(),
                saved: new Date().toISOString()}};
  const blob = new Blob([JSON.stringify(data, null, 2)], {{type: 'application/json'}});
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = 'votes.json';
  document.body.appendChild(a);
  a.click();
  a.remove();
}});
</script>
</body></html>
"""

_CASE = """<div class="case"><div class="prompt"><b>{i}.</b> {prompt}</div>
<div class="pair">
<figure><video src="{v1}" controls loop muted playsinline></video>
<figcaption><label><input type="radio" name="{name}" value="1"> Motion 1</label></figcaption>
</figure>
<figure><video src="{v2}" controls loop muted playsinline></video>
<figcaption><label><input type="radio" name="{name}" value="2"> Motion 2</label></figcaption>
</figure>
</div></div>"""


def compare_runs(dir_a: str | Path, dir_b: str | Path, out: str | Path, *,
                 cases: list[str] | None = None, seed: int = 0, side_by_side_videos: bool = True,
                 embed: bool = False,
                 progress: Callable[[str], None] | None = None) -> dict:
    """Build the comparison of two task folders in ``out`` (see the module docstring).

    ``embed``: put the videos into the page as data URIs (one file to send to volunteers).
    Returns ``{"cases": [...], "page": path, "order": {case: ["A", "B"] or ["B", "A"]}}``.
    Raises :class:`CompareError` when the two folders share no finished case."""
    a_dir, b_dir, out = Path(dir_a), Path(dir_b), Path(out)
    for d in (a_dir, b_dir):
        if not d.is_dir():
            raise CompareError(f"{d} is not a folder of task runs")
    a, b = finished_cases(a_dir), finished_cases(b_dir)
    names = [n for n in a if n in b and (cases is None or n in cases)]
    if not names:
        raise CompareError(f"{a_dir} and {b_dir} have no finished case in common "
                           f"(A has {len(a)}, B has {len(b)})")
    rng = np.random.default_rng(seed)
    videos = out / "videos"
    videos.mkdir(parents=True, exist_ok=True)
    order: dict[str, list[str]] = {}
    blocks = []
    for i, name in enumerate(names):
        if progress:
            progress(name)
        va, vb = ensure_video(a[name]), ensure_video(b[name])
        report = RunFolder(a[name]).read_report()
        prompt = report.instruction if report is not None else name
        first = ["A", "B"] if rng.random() < 0.5 else ["B", "A"]
        order[name] = first
        src = {"A": va, "B": vb}
        shown = []
        for k, who in enumerate(first, start=1):
            dst = videos / f"{name}_{k}{src[who].suffix}"
            shutil.copyfile(src[who], dst)
            shown.append(dst)
        if side_by_side_videos:
            side_by_side(va, vb, videos / f"{name}{'.gif' if va.suffix == '.gif' else '.mp4'}",
                         f"{prompt}    (left: A = {a_dir.name}, right: B = {b_dir.name})")
        srcs = [_data_uri(v) if embed else f"videos/{v.name}" for v in shown]
        blocks.append(_CASE.format(i=i + 1, prompt=html.escape(prompt), name=html.escape(name),
                                   v1=srcs[0], v2=srcs[1]))
    page = out / "index.html"
    page.write_text(_PAGE.format(px=VIDEO_PX, cases="\n".join(blocks),
                                 order=json.dumps(order),
                                 runs=json.dumps({"A": str(a_dir), "B": str(b_dir)})))
    (out / "order.json").write_text(json.dumps({"A": str(a_dir), "B": str(b_dir),
                                                "order": order}, indent=2))
    return {"cases": names, "page": str(page), "order": order}
