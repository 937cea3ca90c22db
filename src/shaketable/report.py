"""Self-contained HTML lab reports: one channel's harmonics and a swept sine's.

One file each (:func:`build_report`, :func:`build_sweep_report`), figures embedded as PNG, no network.

Each report opens with the verdict (when one is given) and the test's metadata (test id, operator, notes, date
and time, shaketable's version, the command line, every setting), then the results with a unit in every column
header, numbers to significant digits (:func:`shaketable._tables.significant`), and the paper's equation
numbers as footnotes.
"""

from __future__ import annotations

import base64
import html
import io
import math
import numbers
import os
import shlex
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from . import __version__
from ._numbers import with_uncertainty
from ._tables import harmonic_table, significant, write_table
from .diagnostics import Diagnostic
from .distortion import decibels
from .errors import InvalidParameterError
from .estimation import check_reference, estimate
from .harmonics import HarmonicEstimate
from .records import segment
from .tracking import track
from .units import canonical, label
from .verdict import Spec, evaluate

if TYPE_CHECKING:
    from matplotlib.figure import Figure
    from numpy.typing import ArrayLike

    from .io import Channel
    from .progress import Progress
    from .sweeps import SweepResult

__all__ = ["DPI", "WrittenReport", "build_report", "build_sweep_report", "harmonic_table", "write_harmonic_table",
           "write_lab_report", "write_report", "write_sweep_report"]

DPI = 150  # the embedded figures' resolution

_esc = html.escape

PathLike = str | os.PathLike[str]
# (key, label, value) rows of the metadata table, under a section's title.
Rows = list[tuple[str, str, str]]


class _CheckLike(Protocol):
    """What a report reads of one check (:class:`shaketable.verdict.Check` has it, and more)."""

    @property
    def name(self) -> str: ...
    @property
    def measured(self) -> object: ...
    @property
    def limit(self) -> object: ...
    @property
    def unit(self) -> str | None: ...
    @property
    def passed(self) -> bool: ...


class _VerdictLike(Protocol):
    """What a report reads of a verdict: an ``outcome`` and ``checks`` (:class:`shaketable.verdict.Verdict`)."""

    @property
    def outcome(self) -> str: ...
    @property
    def checks(self) -> Iterable[_CheckLike]: ...


def write_harmonic_table(est: HarmonicEstimate, path: PathLike) -> Path:
    """Write :func:`harmonic_table` of ``est`` as CSV or Parquet, by the file's suffix (every digit kept).

    Parameters
    ----------
    est : HarmonicEstimate
        The estimate.
    path : str or path-like
        The file (``.csv`` or ``.parquet``).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    write_table(harmonic_table(est), path)
    return Path(path)


def _png(fig: Figure) -> bytes:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=DPI)
    return buffer.getvalue()


def _value(x: object) -> str:
    """A number to significant digits, anything else as text."""
    if x is None:
        return "n/a"
    if isinstance(x, numbers.Real) and not isinstance(x, bool):
        return significant(float(x))
    return str(x)


def _percent(fraction: float) -> str:
    """A fraction in percent, to significant digits (``undefined`` when not finite)."""
    return "undefined" if not math.isfinite(fraction) else significant(100.0 * fraction)


def _dbc(fraction: float) -> str:
    """A fraction in dBc, to significant digits (``undefined`` when not finite)."""
    db = decibels(fraction)  # -inf for 0, NaN for NaN: both undefined
    return significant(db) if math.isfinite(db) else "undefined"


# -- the pieces both reports share -------------------------------------------------------------------------------

def _test_rows(*, test_id: str | None, operator: str | None, notes: str | None,
               command: str | Sequence[object] | None, created: datetime | None) -> Rows:
    """The test's metadata rows: id, operator, date and time, version, command line, notes."""
    when = (datetime.now() if created is None else created).astimezone()  # a naive time is taken as local
    if command is None:
        command_text = "(not given: made through the Python API)"
    else:
        command_text = command if isinstance(command, str) else shlex.join(str(c) for c in command)
    return [
        ("test_id", "Test id", test_id or "(not given)"),
        ("operator", "Operator", operator or "(not given)"),
        ("created", "Date and time", when.isoformat(timespec="seconds")),
        ("version", "shaketable version", __version__),
        ("command", "Command line", command_text),
        ("notes", "Notes", notes or "(none)"),
    ]


def _metadata_html(sections: Sequence[tuple[str, Rows]]) -> str:
    """``<table id="metadata">``: one header row per section, then ``(key, label, value)`` rows, all escaped."""
    rows = []
    for title, items in sections:
        rows.append(f'<tr><th colspan="2" class="section">{_esc(title)}</th></tr>')
        for key, name, value in items:
            cls = ' class="notes"' if key == "notes" else (' class="command"' if key == "command" else "")
            rows.append(f'<tr data-key="{_esc(key)}"><th scope="row">{_esc(name)}</th>'
                        f'<td{cls}>{_esc(str(value))}</td></tr>')
    return '<table id="metadata">\n' + "\n".join(rows) + "\n</table>"


def _verdict_html(verdict: _VerdictLike | None) -> str:
    """The banner (green PASS, red FAIL) and the table of checks of a verdict.

    The verdict is an object with ``outcome`` and ``checks``, each check with ``name, measured, limit, unit,
    passed``.
    """
    if verdict is None:
        return ""
    outcome = str(verdict.outcome).lower()
    kind = outcome if outcome in ("pass", "fail") else "other"
    checks = list(verdict.checks)
    failed = sum(1 for c in checks if not c.passed)
    said = (f"all {len(checks)} checks within their limits" if not failed
            else f"{failed} of {len(checks)} checks outside their limits")
    def texts(c: _CheckLike) -> tuple[str, str, str]:
        # shaketable.verdict.Check has its own display texts; any object of that shape will do
        if hasattr(c, "measured_text"):
            shown: Any = c  # a Check, or any object with its display texts
            return shown.label, shown.measured_text, shown.limit_text
        return str(c.name), _value(c.measured), _value(c.limit)

    rows = "\n".join(
        f'<tr class="{"pass" if c.passed else "fail"}"><td>{_esc(name)}</td><td>{_esc(measured)}</td>'
        f'<td>{_esc(limit)}</td><td>{_esc(str(c.unit or "-"))}</td>'
        f'<td>{"pass" if c.passed else "FAIL"}</td></tr>'
        for c in checks for name, measured, limit in [texts(c)])
    return (f'<div id="verdict" class="verdict {kind}" data-outcome="{_esc(outcome)}">'
            f'<strong>{_esc(outcome.upper())}</strong> {_esc(said)}</div>\n'
            '<table id="checks"><tr><th>Check</th><th>Measured</th><th>Limit</th><th>Unit</th><th>Result</th></tr>\n'
            f"{rows}</table>")


def _figures_html(images: Mapping[str, bytes], captions: Mapping[str, str]) -> str:
    return "\n".join(
        f'<figure><img alt="{_esc(name)}" src="data:image/png;base64,{base64.b64encode(data).decode()}">'
        f"<figcaption>Figure {i}: {_esc(captions.get(name, name))}</figcaption></figure>"
        for i, (name, data) in enumerate(images.items(), start=1))


def _warnings_html(warnings: Iterable[Diagnostic]) -> str:
    items = "".join(f"<li>{_esc(w.message)} <code>{_esc(w.code.value)}</code></li>" for w in warnings)
    return f"<h2>Warnings</h2><ul id=\"warnings\">{items}</ul>" if items else ""


_STYLE = """
body { font-family: sans-serif; max-width: 64rem; margin: 2rem auto; color: #222; }
table { border-collapse: collapse; margin: 1rem 0; } td, th { border: 1px solid #bbb; padding: 0.25rem 0.6rem; }
td { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; } th { background: #eee; }
td:first-child { text-align: left; } th[scope="row"] { text-align: left; font-weight: normal; }
th.section { text-align: left; background: #ddd; }
#metadata td { text-align: left; white-space: normal; } td.notes { white-space: pre-wrap; } \
td.command { font-family: monospace; }
.verdict { padding: 0.8rem 1.2rem; font-size: 1.4rem; color: white; border-radius: 0.3rem; }
.verdict.pass { background: #1b7a3a; } .verdict.fail { background: #b3261e; } .verdict.other { background: #666; }
tr.fail td { color: #b3261e; font-weight: bold; }
figure { margin: 1rem 0; } img { max-width: 100%; } .footnotes { font-size: 0.9rem; color: #444; }
"""

_SCRIPT = """
// Records each figure's rendered size on the page (read by the browser test).
window.addEventListener("load", function () {
  document.querySelectorAll("img").forEach(function (img) {
    img.setAttribute("data-rendered", img.naturalWidth + "x" + img.naturalHeight);
  });
  document.body.setAttribute("data-loaded", "yes");
});
"""


def _page(title: str, body: str, figures: int) -> str:
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{_esc(title)}</title>
<style>{_STYLE}</style></head>
<body>
<h1>{_esc(title)}</h1>
{body}
<p><small>Made by shaketable: {figures} figures embedded at {DPI} dpi; no network resources.</small></p>
<script>{_SCRIPT}</script>
</body></html>
"""


def _write(path: PathLike, text: str) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


# -- one channel ---------------------------------------------------------------------------------------------------

_CAPTIONS = {
    "signal": "signal and its reconstruction, eq. (10), first five periods",
    "spectrum": "spectrum with the harmonics marked (the paper's Fig. 10)",
    "amplitudes": "harmonic amplitudes over time, SA against RLS (Fig. 11)",
    "phases": "harmonic phases over time, SA against RLS (Fig. 12)",
    "harmonics": "each harmonic extracted over time, eq. (13), SA (Fig. 13)",
    "residual": "residual a(k) - a_hat(k)",
}

_FOOTNOTES = """<ol id="footnotes" class="footnotes">
<li>Amplitude and phase from the fitted weights, eq. (12): A<sub>n</sub> = &radic;(x<sub>n1</sub>&sup2; +
x<sub>n2</sub>&sup2;), &phi;<sub>n</sub> = atan2(x<sub>n2</sub>, x<sub>n1</sub>) (the paper prints tan; atan2 keeps
the quadrant). Each harmonic is A<sub>n</sub> sin(2&pi; n f<sub>0</sub> t + &phi;<sub>n</sub>), t from the first
sample analysed; amplitudes are peak values.</li>
<li>&phi;<sub>n</sub> &minus; n &phi;<sub>1</sub>, wrapped to (&minus;180, 180]: the waveform's shape whatever the
record's start.</li>
<li>dBc: 20 log<sub>10</sub>(A<sub>n</sub> / A<sub>1</sub>), decibels relative to the fundamental.</li>
<li>THD, eq. (14): &radic;(&Sigma;<sub>n=2..N</sub> A<sub>n</sub>&sup2;) / A<sub>1</sub>; THD<sub>R</sub>: the same
over the RMS of all N harmonics, &radic;(&Sigma;<sub>n=2..N</sub> A<sub>n</sub>&sup2;) / \
&radic;(&Sigma;<sub>n=1..N</sub>
A<sub>n</sub>&sup2;); distortion incl. noise: &radic;(a<sub>rms</sub>&sup2; &minus; a<sub>1,rms</sub>&sup2;) /
a<sub>1,rms</sub>, the residual included. In dBc: 20 log<sub>10</sub> of the ratio.</li>
<li>Standard uncertainty (k = 1, GUM first order) from the fit's covariance &sigma;&sup2; (J'J)<sup>&minus;1</sup>,
with f<sub>0</sub>'s column when it was estimated, widened where the residual's spectrum shows correlated noise
(docs/conventions.md).</li>
<li>IEEE 1241 / MATLAB sinad, snr, sfdr: SINAD = P<sub>1</sub> / (harmonics 2..N + noise), SNR = P<sub>1</sub> /
noise with harmonics 1..N excluded, SFDR = A<sub>1</sub> over the largest harmonic or residual line, ENOB =
(SINAD &minus; 1.76) / 6.02.</li>
</ol>"""


def _f0_setting(f0: float | str, refine: bool) -> str:
    if isinstance(f0, str):
        return "auto: searched over the whole band"
    return f"{f0:g} Hz nominal, refined within +-10 %" if refine else f"{f0:g} Hz, taken as exact"


def _f0_result(est: HarmonicEstimate) -> str:
    if est.f0_source == "given":
        return f"{est.f0:.9g} Hz (given)"
    how = f"refined from {est.f0_nominal:g} Hz" if est.f0_source == "refined" else "found"
    return f"{with_uncertainty(est.f0, est.f0_std)} Hz ({how}; u, k = 1)"


def _segment_text(channel: Channel, start: float | None, end: float | None) -> str:
    if start is None and end is None:
        return f"the whole record, 0 s to {channel.duration:g} s"
    stop = channel.duration if end is None else min(end, channel.duration)
    return f"{start or 0:g} s to {stop:g} s from the first sample"


def _gain_label(est: HarmonicEstimate, reference: object) -> str:
    ref_unit = canonical(getattr(reference, "unit", "") or "")
    if (est.unit or "") == ref_unit:
        return "Gain A1 / A1,ref [1]"
    return f"Gain A1 / A1,ref [{est.unit or '1'} / {ref_unit or '1'}]"


def _reference_html(est: HarmonicEstimate, reference: object) -> str:
    if est.reference is None:
        return ""
    ref = est.reference
    gain, phase = ref["gain"], ref["phase"]
    return (f'<h2>Against the reference channel</h2>\n<table id="reference">'
            f'<tr><th>Reference channel</th><th>{_esc(_gain_label(est, reference))}</th><th>Gain [dB]</th>'
            f'<th>Phase of A1 re reference [deg]</th></tr>'
            f'<tr><td>{_esc(str(ref["channel"] or "(array)"))}</td><td id="reference_gain" data-value="{gain!r}">'
            f'{significant(gain)}</td><td>{_dbc(gain)}</td><td id="reference_phase" data-value="{phase!r}">'
            f'{significant(math.degrees(phase))}</td></tr></table>\n'
            "<p>The fundamental's gain and phase against the reference's fundamental, fitted at the same f<sub>0</sub>"
            " over the same samples (least squares); each harmonic's phase relative to the fundamental is the table's"
            " last column.</p>")


def _harmonics_html(est: HarmonicEstimate) -> str:
    frame = harmonic_table(est)
    unit = f" [{_esc(est.unit)}]" if est.unit else ""
    head = ("<tr><th>Harmonic</th><th>Frequency [Hz]</th><th>Amplitude" + unit + "<sup>1</sup></th>"
            "<th>% of A1</th><th>dBc<sup>3</sup></th><th>Phase [deg]<sup>1</sup></th>"
            "<th>Phase re fundamental [deg]<sup>2</sup></th>"
            "<th>u(Amplitude)" + unit + "<sup>5</sup></th><th>u(Phase) [deg]<sup>5</sup></th></tr>")
    columns = list(frame.columns)
    order = [columns[i] for i in (0, 1, 2, 4, 5, 6, 8, 3, 7)]  # the u columns last, as a certificate has them
    rows = "\n".join(
        "<tr>" + f"<td>{int(r[0])}</td><td>{significant(r[1], 6)}</td>"
        + "".join(f"<td>{significant(v)}</td>" for v in r[2:]) + "</tr>"
        for r in frame[order].itertuples(index=False))
    return f'<table id="harmonics">{head}\n{rows}</table>'


def _distortion_html(est: HarmonicEstimate) -> str:
    missing = " (no fundamental)" if est.fundamental_missing else ""
    rows = [("THD<sup>4</sup> (eq. 14)", "thd", est.thd), ("THD<sub>R</sub><sup>4</sup>", "thd_r", est.thd_r),
            ("Distortion incl. noise<sup>4</sup>", "distortion_value", est.distortion)]
    body = "\n".join(
        f'<tr><td>{name}</td><td id="{key}" data-value="{value!r}">{_percent(value)}{missing if key != "thd_r" else ""}'
        f'</td><td id="{key}_dbc">{_dbc(value)}</td></tr>' for name, key, value in rows)
    table = f'<table id="distortion"><tr><th>Quantity</th><th>Value [%]</th><th>Value [dBc]</th></tr>\n{body}</table>'
    if est.thd_u is not None and math.isfinite(est.thd):
        table += f'<p id="thd_u">u(THD)<sup>5</sup> = {significant(100.0 * est.thd_u, 2)} % (k = 1)</p>'
    measures = [("SINAD", "sinad_db", est.sinad_db, "dB"), ("SNR (harmonics excluded)", "snr_db", est.snr_db, "dB"),
                ("SFDR", "sfdr_db", est.sfdr_db, "dB"), ("ENOB", "enob", est.enob, "bits")]
    body = "\n".join(f'<tr><td>{name}<sup>6</sup></td><td id="{key}" data-value="{value!r}">{significant(value)}</td>'
                     f"<td>{u}</td></tr>" for name, key, value, u in measures)
    return table + f'<table id="measures"><tr><th>Measure</th><th>Value</th><th>Unit</th></tr>\n{body}</table>'


def _fit_html(est: HarmonicEstimate) -> str:
    unit = _esc(label(est.unit))
    rows = [(f"Offset{unit}", est.offset), (f"Residual RMS{unit}", est.residual_rms)]
    if est.trend:
        rows.insert(1, (f"Trend [{_esc(est.unit)}/s]" if est.unit else "Trend [1/s]", est.trend))
    body = "".join(f"<tr><td>{name}</td><td>{significant(v)}</td></tr>" for name, v in rows)
    return f'<table id="fit"><tr><th>Quantity</th><th>Value</th></tr>{body}</table>'


def _analyse(channel: Channel, *, f0: float | str, refine: bool = False, harmonics: int = 6, method: str = "sa",
             seed: int | None = 0, start: float | None = None, end: float | None = None,
             reference: Channel | ArrayLike | None = None, test_id: str | None = None, operator: str | None = None,
             notes: str | None = None, command: str | Sequence[object] | None = None,
             verdict: _VerdictLike | None = None, spec: Spec | None = None, created: datetime | None = None,
             figures_dir: PathLike | None = None,
             progress: Progress | None = None) -> tuple[str, HarmonicEstimate, _VerdictLike | None]:
    """The report's text, the estimate it shows and its verdict (``verdict`` as given, or ``spec``'s on it)."""
    from .plotting import report_figures

    def step(label: str) -> None:
        if progress is not None:
            progress.step(label)

    part = channel.segment(start, end)
    ref_part = None
    if reference is not None:
        if hasattr(reference, "segment"):
            ref_part = reference.segment(start, end)
        else:
            ref_part = segment(reference, channel.fs, start=start, end=end)
        check_reference(ref_part, fs=part.fs, n_samples=part.n_samples)  # now, not after the estimate
    values = part.values
    if spec is not None and verdict is not None:
        raise InvalidParameterError("give a verdict or a spec to make one, not both")
    if spec is not None:
        spec.require(harmonics=harmonics, reference=ref_part is not None)
    est = estimate(part, f0=f0, refine=refine, harmonics=harmonics, method=method, seed=seed, reference=ref_part)
    if spec is not None:
        verdict = evaluate(est, spec)
    step("estimate")
    tracks = []
    for m in ("sa", "rls"):
        seeded: dict[str, Any] = {"seed": seed} if m == "sa" else {}  # rls takes no seed
        tracks.append(track(part, f0=est.f0, method=m, harmonics=harmonics, reference=est.weights, **seeded))
        step(f"track {m}")
    images = {name: _png(fig) for name, fig in report_figures(est, values, tracks).items()}
    step("figures")
    if figures_dir is not None:
        out = Path(figures_dir)
        out.mkdir(parents=True, exist_ok=True)
        for name, data in images.items():
            (out / f"{name}.png").write_bytes(data)
    reference_name = "none" if est.reference is None else str(est.reference["channel"] or "(array)")
    sections = [
        ("Test", _test_rows(test_id=test_id, operator=operator, notes=notes, command=command, created=created)),
        ("Record", [("file", "File", channel.source or "(array)"), ("channel", "Channel", channel.name or "(array)"),
                    ("unit", "Unit", est.unit or "(not given)"), ("fs", "Sampling [Hz]", f"{channel.fs:g}"),
                    ("samples", "Samples analysed", f"{values.size} ({values.size / channel.fs:g} s)")]),
        ("Settings", [("f0_setting", "Fundamental asked", _f0_setting(f0, refine)),
                      ("harmonics", "Harmonics", str(est.harmonics)), ("method", "Method", est.method),
                      ("seed", "Seed", "none (deterministic)" if est.seed is None else str(est.seed)),
                      ("segment", "Segment", _segment_text(channel, start, end)),
                      ("reference", "Reference channel", reference_name)]),
        ("Result", [("f0", "Fundamental", _f0_result(est))]),
    ]
    title = f"Harmonic analysis of {channel.name or 'a record'}" + (f" ({test_id})" if test_id else "")
    body = "\n".join([
        _verdict_html(verdict),
        "<h2>Test and settings</h2>", _metadata_html(sections),
        "<h2>Harmonics</h2>", _harmonics_html(est),
        "<h2>THD</h2>", _distortion_html(est), _fit_html(est),
        _reference_html(est, ref_part),
        _FOOTNOTES,
        _warnings_html(est.warnings),
        "<h2>Figures</h2>", _figures_html(images, _CAPTIONS),
    ])
    return _page(title, body, len(images)), est, verdict


def build_report(channel: Channel, *, f0: float | str, refine: bool = False, harmonics: int = 6, method: str = "sa",
                 seed: int | None = 0, start: float | None = None, end: float | None = None,
                 reference: Channel | ArrayLike | None = None, test_id: str | None = None,
                 operator: str | None = None, notes: str | None = None, command: str | Sequence[object] | None = None,
                 verdict: _VerdictLike | None = None, spec: Spec | None = None, created: datetime | None = None,
                 figures_dir: PathLike | None = None, progress: Progress | None = None) -> str:
    """The HTML lab report of one channel: verdict, metadata and settings, the harmonic table, THD, figures.

    Parameters
    ----------
    channel : shaketable.io.Channel
        The record; ``start``/``end`` cut the part analysed.
    f0, refine, harmonics, method, seed
        As :func:`shaketable.estimate` (``f0="auto"`` searches); defaults ``refine=False``, ``harmonics=6``,
        ``method="sa"``, ``seed=0``.
    start, end : float, optional
        The part analysed [s from the record's first sample] (default: the whole record).
    reference : Channel or array_like, optional
        A channel sampled with ``channel`` (the whole record: it is cut as ``channel`` is): the
        fundamental's gain and phase against the reference's.
    test_id, operator, notes : str, optional
        The test's metadata, shown as given (escaped).
    command : str or sequence of str, optional
        The command line that made the report (the CLI passes its own).
    verdict : optional
        An object with ``outcome`` ("pass" or "fail") and ``checks`` (each with ``name, measured, limit,
        unit, passed``), shown as a banner at the top and a table of checks.
    spec : shaketable.Spec, optional
        The test's limits: the report shows their :func:`shaketable.evaluate` on its estimate (not with ``verdict``).
    created : datetime, optional
        When the test was analysed (default now; a naive time is taken as local).
    figures_dir : path, optional
        Also write every figure there as PNG.
    progress : shaketable.progress.Progress, optional
        Advanced through 5 steps.

    Returns
    -------
    str
        The report, one self-contained HTML page.

    Raises
    ------
    InvalidParameterError
        Both ``verdict`` and ``spec``, a ``spec`` the analysis cannot check, a reference not sampled with the
        channel, or an estimate's setting out of range.
    """
    return _analyse(channel, f0=f0, refine=refine, harmonics=harmonics, method=method, seed=seed, start=start,
                    end=end, reference=reference, test_id=test_id, operator=operator, notes=notes, command=command,
                    verdict=verdict, spec=spec, created=created, figures_dir=figures_dir, progress=progress)[0]


@dataclass(frozen=True, eq=False)
class WrittenReport:
    """What :func:`write_lab_report` wrote.

    Attributes
    ----------
    path : pathlib.Path
        The report's file.
    estimate : HarmonicEstimate
        The estimate it shows.
    verdict : Verdict or None
        Its verdict (None without one).
    """

    path: Path
    estimate: HarmonicEstimate
    verdict: _VerdictLike | None


def write_lab_report(channel: Channel, path: PathLike, *, table: PathLike | None = None,
                     **options: Any) -> WrittenReport:
    """Write :func:`build_report` to ``path``, and give the estimate and verdict it shows.

    Nothing is written until the analysis is done.

    Parameters
    ----------
    channel : shaketable.io.Channel
        The record.
    path : str or path-like
        The report's file.
    table : str or path-like, optional
        Also write the harmonic table there (.csv or .parquet).
    **options
        As :func:`build_report`.

    Returns
    -------
    WrittenReport
        The report's path, its estimate and its verdict.

    Raises
    ------
    InvalidParameterError
        As :func:`build_report`, or a table file of another suffix.
    """
    text, est, verdict = _analyse(channel, **options)
    if table is not None:
        write_harmonic_table(est, table)
    path = _write(path, text)
    if options.get("progress") is not None:
        options["progress"].step("written")
    return WrittenReport(path=path, estimate=est, verdict=verdict)


def write_report(channel: Channel, path: PathLike, *, table: PathLike | None = None, **options: Any) -> Path:
    """Write :func:`build_report` to ``path``; :func:`write_lab_report` gives the estimate and the verdict too.

    Parameters
    ----------
    channel : shaketable.io.Channel
        The record.
    path : str or path-like
        The report's file.
    table : str or path-like, optional
        Also write the harmonic table there (.csv or .parquet).
    **options
        As :func:`build_report`.

    Returns
    -------
    pathlib.Path
        The report's path.

    Raises
    ------
    InvalidParameterError
        As :func:`write_lab_report`.
    """
    return write_lab_report(channel, path, table=table, **options).path


# -- a swept sine ------------------------------------------------------------------------------------------------

def _sweep_settings(result: SweepResult) -> Rows:
    if result.source == "drive":
        rows = [("phase", "Phase of the fundamental", f"from the drive channel '{result.drive_channel}'")]
    else:
        rate = "octaves/min" if result.law == "log" else "Hz/s"
        rows = [("phase", "Phase of the fundamental", f"the {result.law} sweep law"),
                ("f_start", "Sweep start frequency [Hz]", f"{result.f_start:g}"),
                ("f_end", "Sweep end frequency [Hz]", f"{result.f_end:g}"),
                ("rate", f"Sweep rate [{rate}]", f"{result.rate:g}"),
                ("start_time", "Sweep start [s from the first sample]", significant(result.start_time, 8))]
    return rows + [("harmonics", "Harmonics", str(result.harmonics)),
                   ("periods", "Window [periods of the local fundamental]", f"{result.periods:g}")]


def _sweep_table_html(result: SweepResult) -> str:
    unit = f" [{_esc(result.unit)}]" if result.unit else ""
    drive = result.source == "drive"
    head = ("<tr><th>Time [s]</th><th>f<sub>0</sub> [Hz]</th>"
            + "".join(f"<th>A{n}{unit}</th>" for n in range(1, result.harmonics + 1))
            + "<th>THD [%]</th><th>THD [dBc]</th><th>Distortion incl. noise [%]</th>"
            + (f"<th>Gain A1 / A1,drive [{_esc(result.unit or '1')} per drive unit]</th><th>Phase lag [deg]</th>"
               if drive else "") + "</tr>")
    rows = []
    for p in result.points:
        cells = [significant(p.time, 6), significant(p.f0, 6), *(significant(a) for a in p.amplitudes),
                 significant(100 * p.thd), _dbc(p.thd), significant(100 * p.distortion)]
        if drive:
            cells += [significant(p.gain), significant(None if p.phase_lag is None else math.degrees(p.phase_lag))]
        rows.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
    return f'<table id="points">{head}\n' + "\n".join(rows) + "</table>"


def build_sweep_report(result: SweepResult, *, test_id: str | None = None, operator: str | None = None,
                       notes: str | None = None, command: str | Sequence[object] | None = None,
                       verdict: _VerdictLike | None = None, created: datetime | None = None) -> str:
    """The HTML lab report of a :class:`shaketable.sweeps.SweepResult`.

    It holds the verdict, metadata and settings, each harmonic's amplitude and THD against frequency (log
    axis), and the table of points.

    Parameters
    ----------
    result : SweepResult
        The swept-sine analysis.
    test_id, operator, notes, command, verdict, created
        As :func:`build_report`.

    Returns
    -------
    str
        The report, one self-contained HTML page.
    """
    from .plotting import sweep_figure

    images = {"sweep": _png(sweep_figure(result))}
    f = result.f0
    sections = [
        ("Test", _test_rows(test_id=test_id, operator=operator, notes=notes, command=command, created=created)),
        ("Record", [("file", "File", result.file or "(array)"), ("channel", "Channel", result.channel or "(array)"),
                    ("unit", "Unit", result.unit or "(not given)"), ("fs", "Sampling [Hz]", f"{result.fs:g}"),
                    ("points", "Points", f"{len(result.points)}, {f.min():g} Hz to {f.max():g} Hz")]),
        ("Settings", _sweep_settings(result)),
    ]
    title = f"Swept-sine analysis of {result.channel or 'a record'}" + (f" ({test_id})" if test_id else "")
    body = "\n".join([
        _verdict_html(verdict),
        "<h2>Test and settings</h2>", _metadata_html(sections),
        "<h2>Harmonics and THD against frequency</h2>",
        _figures_html(images, {"sweep": "each harmonic's amplitude, and THD (eq. 14) and the distortion incl. "
                                        "noise, against the fundamental frequency (log axes)"}),
        "<h2>Points</h2>", _sweep_table_html(result),
        ('<ol id="footnotes" class="footnotes"><li>Each point fits a window of the stated periods centred where the '
        "sweep passes f<sub>0</sub>, harmonic n at n times the fundamental's phase; A<sub>n</sub> by eq. (12). THD by "
        "eq. (14): &radic;(&Sigma;<sub>n=2..N</sub> A<sub>n</sub>&sup2;) / A<sub>1</sub>; in dBc 20 "
        "log<sub>10</sub> of it. Points where harmonic n is above Nyquist leave A<sub>n</sub> as n/a.</li></ol>"),
        _warnings_html(result.warnings),
    ])
    return _page(title, body, len(images))


def write_sweep_report(result: SweepResult, path: PathLike, **options: Any) -> Path:
    """Write :func:`build_sweep_report` to ``path``.

    Parameters
    ----------
    result : SweepResult
        The swept-sine analysis.
    path : str or path-like
        The report's file.
    **options
        As :func:`build_sweep_report`.

    Returns
    -------
    pathlib.Path
        The report's path.
    """
    return _write(path, build_sweep_report(result, **options))
