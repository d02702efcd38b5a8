"""``orbits reproduce``: run the studies of the founding papers and write one HTML report.

Each study is a module of :mod:`orbits.studies` run in its own process, ``python -m orbits.studies.NAME``
(so a crash or a memory blow-up in one does not take the others down, and every study starts from cold
caches — the timings are honest). It writes its figures, tables, ``summary.md`` and ``claims_NAME.json`` into its folder
under ``out``; the report gathers them into ``out/report.html``: figures embedded as base64 PNG (the
page opens from disk, by e-mail, without a server), the summaries rendered from Markdown, the
papers' claims beside what was computed, and the run times. A study that fails is shown as failed,
with the end of its log, and makes ``reproduce`` raise after the report is written.
"""

from __future__ import annotations

import base64
import html
import json
import os
import platform
import subprocess
import sys
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from .errors import Interrupted, ModelError, OrbitsError
from .extras import require
from .files import atomic_write
from .progress import progress_bar

TIMINGS = "timings.json"


@dataclass(frozen=True)
class Run:
    """One study's run: its exit code, wall time [s] and log file."""

    name: str
    returncode: int
    seconds: float
    quick: bool
    log: str


INTERRUPTED = 130
"""The exit code recorded for a study stopped by Ctrl-C (the shell's 128 + SIGINT)."""


def reproduce(out: Path | str = "out", quick: bool = False, only: list[str] | None = None,
              progress: bool | None = None, resume: bool = False) -> Path:
    """Run the studies (all, or those named in ``only``) into ``out/<folder>`` and write ``out/report.html``.

    The report covers every study whose outputs exist in ``out``, including ones run earlier, so
    ``only`` re-runs a part and refreshes the report.

    Parameters
    ----------
    out : the output folder.
    quick : the studies' short forms.
    only : names of the studies to run (default: all).
    progress : a bar over studies (None: only on a terminal).
    resume : skip the chosen studies that already ran to completion into ``out`` in the same form (``quick``),
        as an interrupted run leaves them.

    Returns
    -------
    Path
        the report.

    Raises
    ------
    ModelError
        an unknown study name.
    OrbitsError
        a study failed (raised after writing the report).
    Interrupted
        Ctrl-C: the study running is stopped and recorded as interrupted, the report of what exists is
        written, and ``partial`` is its path.
    """
    from orbits.studies import STUDIES

    require("markdown", "report", "the report")  # before the studies run, not after
    out = Path(out)
    names = [s.name for s in STUDIES]
    chosen = [s for s in STUDIES if not only or s.name in only]
    unknown = sorted(set(only or ()) - set(names))
    if unknown:
        raise ModelError(f"unknown studies {unknown}; the studies are {names}")
    out.mkdir(parents=True, exist_ok=True)
    runs = _load_runs(out)
    if resume:
        chosen = [s for s in chosen if not (s.name in runs and runs[s.name].returncode == 0
                                            and runs[s.name].quick == quick)]
    bar = progress_bar(progress, len(chosen), "studies", "study")
    path = out / "report.html"
    try:
        for study in chosen:
            r = runs[study.name] = _run(study, out, quick)
            print(f"  {study.name:24s} {_verdict(r.returncode):11s} {r.seconds:8.1f} s   log {r.log}", file=sys.stderr)
            bar.update()
            if r.returncode == INTERRUPTED:
                raise KeyboardInterrupt
    except KeyboardInterrupt:
        _write_report(out, runs, path)
        raise Interrupted(path, f"interrupted during the study {study.name}; the report of what ran is {path} "
                          "(go on with orbits reproduce --resume)") from None
    finally:
        bar.close()
    _write_report(out, runs, path)
    failed = [s.name for s in chosen if runs[s.name].returncode != 0]
    if failed:
        raise OrbitsError(f"studies {failed} failed (their logs: {[runs[n].log for n in failed]}); "
                          f"the report {path} shows what they left")
    return path


def _verdict(code: int) -> str:
    return "ok" if code == 0 else "interrupted" if code == INTERRUPTED else "FAILED"


def _write_report(out: Path, runs: dict, path: Path) -> None:
    from orbits.studies import STUDIES

    atomic_write(out / TIMINGS, json.dumps({k: vars(v) for k, v in runs.items()}, indent=1))
    atomic_write(path, render(out, STUDIES, runs))


def _run(study, out: Path, quick: bool) -> Run:
    folder = out / study.folder
    folder.mkdir(parents=True, exist_ok=True)
    log = out / "logs" / f"{study.name}.log"
    log.parent.mkdir(parents=True, exist_ok=True)
    command = [sys.executable, "-m", f"orbits.studies.{study.name}", "--out", str(folder)] + (["--quick"] if quick else [])
    t0 = time.perf_counter()
    env = {**os.environ, "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS", "1")}  # see orbits/__init__
    with open(log, "w") as f:
        try:
            code = subprocess.run(command, stdout=f, stderr=subprocess.STDOUT, env=env).returncode
        except KeyboardInterrupt:  # subprocess.run has killed the study; what it wrote so far stays
            code = INTERRUPTED
    return Run(study.name, code, time.perf_counter() - t0, quick, str(log))


def _load_runs(out: Path) -> dict[str, Run]:
    try:
        return {k: Run(**v) for k, v in json.loads((out / TIMINGS).read_text()).items()}
    except (FileNotFoundError, json.JSONDecodeError, TypeError):
        return {}


# ------------------------------------------------------------------ the page
def render(out: Path, studies, runs: dict[str, Run]) -> str:
    """The report page: a table of contents, then per study its status, the claims table, the
    figures and the summary; then the run times and the software versions."""
    body, toc = [], []
    for study in studies:
        folder = out / study.folder
        summary = folder / study.summary
        run = runs.get(study.name)
        if run is None and not summary.exists():
            continue
        toc.append(f'<li><a href="#{study.name}">{html.escape(study.title)}</a></li>')
        body.append(f'<section id="{study.name}"><h2>{html.escape(study.title)}</h2>')
        body.append(_status(run, summary))
        body.append(_claims(folder / f"claims_{study.name}.json"))
        body.append('<div class="figures">' + "".join(_figure(folder / f) for f in study.figures) + "</div>")
        if summary.exists():
            body.append('<div class="summary">' + markdown_html(_demote(summary.read_text(encoding="utf-8"))) +
                        "</div>")
        body.append("</section>")
    rows = "".join(f"<tr><td>{html.escape(r.name)}</td><td>{'quick' if r.quick else 'full'}</td>"
                   f"<td class='num'>{r.seconds:.1f}</td><td>{_verdict(r.returncode).lower()}</td></tr>"
                   for r in runs.values())
    versions = _versions()
    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>orbits — the founding papers reproduced</title>
<style>{_CSS}</style></head>
<body>
<h1>orbits — the founding papers reproduced</h1>
<p class="meta">Written {stamp} by <code>orbits reproduce</code>. {html.escape(versions)}</p>
<nav><ol>{''.join(toc)}<li><a href="#timings">Run times</a></li></ol></nav>
{''.join(body)}
<section id="timings"><h2>Run times</h2>
<table><thead><tr><th>study</th><th>form</th><th>wall time [s]</th><th>status</th></tr></thead>
<tbody>{rows}</tbody></table></section>
</body></html>
"""


def _status(run: Run | None, summary: Path) -> str:
    if run is None:
        return '<p class="meta">Outputs from an earlier run (no timing recorded).</p>'
    form = "quick (short) form" if run.quick else "full form"
    if run.returncode == 0:
        return f'<p class="meta">Ran in {run.seconds:.1f} s, {form}.</p>'
    tail = ""
    if Path(run.log).exists():
        tail = "\n".join(Path(run.log).read_text(errors="replace").splitlines()[-25:])
    what = "INTERRUPTED (Ctrl-C)" if run.returncode == INTERRUPTED else f"FAILED (exit code {run.returncode})"
    return (f'<p class="failed">{what} after {run.seconds:.1f} s, {form}. '
            f'End of the log <code>{html.escape(run.log)}</code>:</p><pre>{html.escape(tail)}</pre>')


def _claims(path: Path) -> str:
    if not path.exists():
        return '<p class="failed">No claims table (claims file missing).</p>'
    rows = json.loads(path.read_text(encoding="utf-8"))
    cells = "".join(f"<tr><td>{html.escape(r['claim'])}</td><td>{html.escape(r['computed'])}</td>"
                    f"<td class='verdict'>{html.escape(r['verdict'])}</td></tr>" for r in rows)
    return ("<h3>What the paper claims, and what was computed</h3><table class='claims'><thead><tr><th>the paper</th>"
            f"<th>computed here</th><th>verdict</th></tr></thead><tbody>{cells}</tbody></table>")


def _figure(path: Path) -> str:
    if not path.exists():
        return f'<figure class="missing"><figcaption>missing figure: {html.escape(path.name)}</figcaption></figure>'
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return (f'<figure><img src="data:image/png;base64,{data}" alt="{html.escape(path.stem)}">'
            f"<figcaption>{html.escape(path.name)}</figcaption></figure>")


def markdown_html(text: str) -> str:
    """HTML of a study's Markdown summary with any raw HTML in it shown as text, not run: the page embeds
    what a study wrote, and a study is code that may print anything (python-markdown's raw-HTML block
    and inline parsers are taken out; tables stay)."""
    md = require("markdown", "report", "the report").Markdown(extensions=["tables"])
    md.preprocessors.deregister("html_block")
    md.inlinePatterns.deregister("html")
    return md.convert(text)


def _demote(markdown_text: str) -> str:
    """Headings one level down: the report's h2 is the study, the summary's own title goes."""
    lines = markdown_text.splitlines()
    if lines and lines[0].startswith("# "):
        lines = lines[1:]
    return "\n".join("#" + line if line.startswith("#") else line for line in lines)


def _versions() -> str:
    from importlib.metadata import PackageNotFoundError, version

    parts = [f"Python {platform.python_version()}"]
    for package in ("orbits", "casadi", "numpy", "scipy"):
        try:
            parts.append(f"{package} {version(package)}")
        except PackageNotFoundError:
            continue
    return ", ".join(parts) + f"; {platform.machine()} {platform.system()}."


_CSS = """
body { font-family: system-ui, sans-serif; max-width: 72rem; margin: 2rem auto; padding: 0 1rem; color: #222;
       line-height: 1.45; }
h1 { font-size: 1.7rem; } h2 { border-bottom: 2px solid #ccc; padding-bottom: .2rem; margin-top: 2.5rem; }
table { border-collapse: collapse; margin: .8rem 0; font-size: .88rem; }
th, td { border: 1px solid #ccc; padding: .25rem .5rem; vertical-align: top; text-align: left; }
th { background: #f3f3f3; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
table.claims td.verdict { font-weight: 600; }
.figures { display: flex; flex-wrap: wrap; gap: 1rem; }
figure { margin: 0; flex: 1 1 30rem; max-width: 100%; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { font-size: .8rem; color: #666; } figure.missing { color: #b00; }
.meta { color: #555; font-size: .9rem; } .failed { color: #b00; font-weight: 600; }
pre { background: #f7f7f7; padding: .6rem; overflow-x: auto; font-size: .8rem; }
code { font-size: .88em; }
"""
