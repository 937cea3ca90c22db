"""Commands over many jobs: ``batch`` (recordings) and ``map`` (the simulator's THD over a grid)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..batch import BatchResult, batch, thd_map
from ..errors import MissingFileError
from ..plant import Nonlinearities
from ..progress import JobProgress
from ._common import (
    EXIT_FAIL,
    _check_output_parent,
    _check_plot_path,
    _percent,
    _print_json,
    _UsageError,
    build_spec,
    print_warnings,
)
from ._plantfile import _plant_file

if TYPE_CHECKING:
    from distributed.security import Security


def _security(args: argparse.Namespace) -> Security | None:
    """The TLS certificates of ``--tls-*`` for a ``tls://`` scheduler, or None without them."""
    given = [args.tls_ca_file, args.tls_cert, args.tls_key]
    if not any(given):
        return None
    if args.scheduler is None or not args.scheduler.startswith("tls://"):
        raise _UsageError("shaketable: --tls-ca-file, --tls-cert and --tls-key need --scheduler tls://HOST:PORT")
    if not all(given):
        raise _UsageError("shaketable: give all three of --tls-ca-file, --tls-cert and --tls-key")

    for path in given:
        if not Path(path).is_file():
            raise MissingFileError(f"{path}: no such certificate or key file")
    from distributed.security import Security

    return Security(tls_ca_file=args.tls_ca_file, tls_client_cert=args.tls_cert, tls_client_key=args.tls_key,
                    require_encryption=True)


def _execution(args: argparse.Namespace, unit: str) -> dict[str, Any]:
    """Where the jobs run (``--workers``, ``--scheduler``) and their progress bar, as keywords of batch and thd_map."""
    if args.workers is not None and args.scheduler is not None:
        raise _UsageError("shaketable: --workers is for the local pool; a Dask cluster has its own workers")
    return {"workers": args.workers, "scheduler": args.scheduler, "timeout": args.timeout,
            "security": _security(args), "progress": JobProgress(unit=unit, quiet=args.quiet)}


def _summary(result: BatchResult, what: str) -> str:
    """What a run wrote and computed, and its first error rows."""
    d = result.to_dict()
    errors = f"{d['errors']} error" + ("" if d["errors"] == 1 else "s")
    lines = [f"wrote {d['output']}: {d['rows']} rows ({d['ok']} ok, {errors}) from {what}",
             f"computed {d['computed']}, reused {d['reused']} from an earlier run, {d['seconds']:.3g} s"]
    bad = result.table[result.table["status"] != "ok"]
    for _, row in bad.head(10).iterrows():
        if "file" in row:
            where = row["file"] + (f" [{row['channel']}]" if row["channel"] else "")
            status = row["status"].removeprefix(row["file"] + ": ")
        else:
            where, status = f"f0 {row['f0']:g} Hz, amplitude {row['amplitude']:g} m/s^2", row["status"]
        lines.append(f"  error  {where}: {status}")
    if len(bad) > 10:
        lines.append(f"  ... and {len(bad) - 10} more error rows (status column)")
    return "\n".join(lines)


def _warn(result: BatchResult) -> None:
    """The run's warnings on stderr."""
    print_warnings(result.warnings)


def _cmd_batch(args: argparse.Namespace) -> int:
    """``shaketable batch``."""
    if args.refine and args.f0 == "auto":
        raise _UsageError("shaketable batch: --refine needs --f0 HZ (a nominal frequency), not --f0 auto")
    if args.band is not None and args.f0 != "auto":
        raise _UsageError("shaketable batch: --band is for --f0 auto; with --refine the band is f0 +-10 %")
    if args.reference is not None and args.column is not None and args.reference == args.column:
        raise _UsageError(f"shaketable batch: --reference names the analysed channel itself ({args.column!r})")
    spec = build_spec(args)  # a bad limit is refused before the table is touched
    result = batch(args.inputs, args.output, f0=args.f0, refine=args.refine, harmonics=args.harmonics,
                   method=args.method, channel=args.column, fs=args.fs, unit=args.unit, scale=args.scale,
                   time_column=args.time_column, seed=args.seed, offset=args.offset, detrend=args.detrend,
                   band=args.band, allow_clipped=args.allow_clipped, output_unit=args.output_unit,
                   skip_rows=args.skip_rows, reference=args.reference, spec=spec, **_execution(args, "files"))
    files = result.table["file"].nunique()
    if args.json:
        out = result.to_dict()
        out["files"] = int(files)
        _print_json(out)
    else:
        print(_summary(result, f"{files} files"))
        if spec is not None:
            print(_verdict_summary(result))
    _warn(result)
    return EXIT_FAIL if result.verdict == "fail" else 0


def _verdict_summary(result: BatchResult) -> str:
    """How many rows pass the limits, and the first that fail."""
    t = result.table
    failed = t[t["verdict"] == "fail"]
    passed = int((t["verdict"] == "pass").sum())
    verdict = result.verdict or "none (no row analysed)"
    lines = [f"verdict {verdict}: {passed} of {passed + len(failed)} rows pass, {len(failed)} fail"]
    for _, row in failed.head(10).iterrows():
        lines.append(f"  fail   {row['file']}" + (f" [{row['channel']}]" if row["channel"] else ""))
    if len(failed) > 10:
        lines.append(f"  ... and {len(failed) - 10} more failed rows (verdict column)")
    return "\n".join(lines)


def _cmd_map(args: argparse.Namespace) -> int:
    """``shaketable map``."""
    if args.linear and args.plant:
        raise _UsageError("shaketable map: --linear and --plant exclude each other")
    _check_plot_path(args.plot, inputs=[args.plant])
    _check_output_parent(args.output, inputs=[args.plant])
    nonlinearities = Nonlinearities.linear() if args.linear else _plant_file(args.plant)
    result = thd_map(args.f0, args.amplitude, args.output, nonlinearities=nonlinearities, harmonics=args.harmonics,
                     seed=args.seed, **_execution(args, "points"))
    table = result.table
    ok = table[table["status"] == "ok"]
    if args.json:
        out = result.to_dict()
        out["max_thd"] = None if ok.empty else float(ok["thd"].max())
        out["saturated_points"] = int(ok["saturated"].astype(bool).sum())
        _print_json(out)
    else:
        print(_summary(result, f"{len(table)} grid points"))
        if not ok.empty:
            worst = ok.loc[ok["thd"].idxmax()]
            print(f"THD_F {_percent(ok['thd'].min())} .. {_percent(ok['thd'].max())} (worst at {worst['f0']:g} Hz, "
                  f"{worst['amplitude']:g} m/s^2); {int(ok['saturated'].astype(bool).sum())} points saturate the table")
    _warn(result)
    if args.plot:
        from ..plotting import save_thd_map

        save_thd_map(table, args.plot)
        print(f"figure written to {args.plot}", file=sys.stderr if args.json else sys.stdout)
    return 0
