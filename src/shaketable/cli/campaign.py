"""Commands over many jobs: ``batch`` (recordings) and ``map`` (the simulator's THD over a grid)."""

from __future__ import annotations

import sys

from ._common import (
    EXIT_FAIL,
    _UsageError,
    _check_output_parent,
    _check_plot_path,
    _percent,
    _plant_file,
    _print_json,
    build_spec,
    print_warnings,
)


def add_execution_arguments(p) -> None:
    """Where the jobs run and how the run reports itself; shared by ``batch`` and ``map``."""
    p.add_argument("-o", "--output", required=True, metavar="FILE.parquet|FILE.csv",
                   help="the result table; rerunning the same command completes it")
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask cluster: tcp://HOST:PORT or tls://HOST:PORT")
    p.add_argument("--timeout", type=float, default=10.0, metavar="S",
                   help="seconds to wait for the scheduler (default 10)")
    p.add_argument("--tls-ca-file", metavar="FILE", help="tls://: certificate authority of the cluster")
    p.add_argument("--tls-cert", metavar="FILE", help="tls://: this client's certificate")
    p.add_argument("--tls-key", metavar="FILE", help="tls://: this client's private key")
    p.add_argument("--quiet", action="store_true", help="no progress bar (there is none when stderr is not a terminal)")
    p.add_argument("--json", action="store_true", help="print a JSON summary instead of a table")


def _security(args):
    given = [args.tls_ca_file, args.tls_cert, args.tls_key]
    if not any(given):
        return None
    if args.scheduler is None or not args.scheduler.startswith("tls://"):
        raise _UsageError("shaketable: --tls-ca-file, --tls-cert and --tls-key need --scheduler tls://HOST:PORT")
    if not all(given):
        raise _UsageError("shaketable: give all three of --tls-ca-file, --tls-cert and --tls-key")
    from pathlib import Path

    from ..errors import MissingFileError

    for path in given:
        if not Path(path).is_file():
            raise MissingFileError(f"{path}: no such certificate or key file")
    from distributed.security import Security

    return Security(tls_ca_file=args.tls_ca_file, tls_client_cert=args.tls_cert, tls_client_key=args.tls_key,
                    require_encryption=True)


def _execution(args, unit: str) -> dict:
    from ..progress import JobProgress

    if args.workers is not None and args.scheduler is not None:
        raise _UsageError("shaketable: --workers is for the local pool; a Dask cluster has its own workers")
    return {"workers": args.workers, "scheduler": args.scheduler, "timeout": args.timeout,
            "security": _security(args), "progress": JobProgress(unit=unit, quiet=args.quiet)}


def _summary(result, what: str) -> str:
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


def _warn(result) -> None:
    print_warnings(result.warnings)


def _cmd_batch(args) -> int:
    from ..batch import batch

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


def _verdict_summary(result) -> str:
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


def _cmd_map(args) -> int:
    from ..batch import thd_map
    from ..plant import Nonlinearities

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
