"""Command line: ``python -m vbi {modes,simulate,identify,sweep,bench} ...``.

Every subcommand reads its inputs and validates them before anything is written; a
user mistake prints one ``vbi: error: ...`` line on stderr and exits with status 2.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from . import __version__, validate
from .errors import ParameterError, VbiError


def _add_param_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("params", metavar="PARAMS.yaml", help="parameter file, e.g. parameters/paper.yaml")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override one parameter (repeatable), e.g. --set roughness.iso_class=A")


def _load_params(args):
    from .parameters import load, parse_assignment
    overrides = dict(parse_assignment(s) for s in args.overrides)
    if getattr(args, "seed", None) is not None:
        overrides["seed"] = args.seed
    return load(args.params, overrides)


# ----------------------------------------------------------------------------- modes
def _cmd_modes(args) -> int:
    import numpy as np
    from . import beam
    params = _load_params(args)
    n_dof = 2 * params.bridge.n_elements  # free DOFs of the simply supported mesh: its number of modes
    n = params.integration.modes_of_interest
    if args.n_modes is not None:
        n = validate.integer("--n-modes", args.n_modes, lo=1, hi=n_dof)
    f, phi = beam.modes(params.bridge, n)
    x = np.asarray(params.instrumented.positions_m or params.bridge_x_m, float)
    H = beam.interpolation_matrix(params.bridge, x)
    from .oma.fdd import normalise_shape
    shapes = normalise_shape((H @ phi).T, x).T  # unit maximum, signs as in the paper's Table 7
    closed = [beam.timoshenko_frequency(params.bridge, k + 1) for k in range(len(f))]
    if args.json:
        json.dump({"frequencies_hz": [float(v) for v in f],
                   "closed_form_hz": [float(v) for v in closed],
                   "sensor_x_m": [float(v) for v in x],
                   "shapes": [[float(v) for v in shapes[:, j]] for j in range(len(f))]},
                  sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    print(f"# bare beam, {params.bridge.n_elements} Timoshenko elements; shapes at unit maximum, signs as Table 7")
    head = "mode  f_FE (Hz)  f_closed (Hz)  " + "  ".join(f"x={v:6.2f} m" for v in x)
    print(head)
    for j in range(len(f)):
        comps = "  ".join(f"{v:+10.3f}" for v in shapes[:, j])
        print(f"{j + 1:4d}  {f[j]:9.3f}  {closed[j]:13.3f}  {comps}")
    return 0


# ----------------------------------------------------------------------------- simulate
def _cmd_simulate(args) -> int:
    """Simulate; every input (and the record's size) is checked and the record computed before
    anything is written; a failed write removes what this run wrote."""
    import time
    from . import plausibility, simulation
    params = _load_params(args)
    if args.duration is not None:
        validate.number("--duration", args.duration, lo=0.0, lo_open=True)
        lo, hi, why = plausibility.BOUNDS["duration_s"]
        if args.duration > hi:
            validate.fail("--duration", args.duration, f"a number > 0 and <= {hi:g} (plausibility bound: {why})")
    out = Path(args.out)
    if out.is_dir():
        raise ParameterError(f"--out = {out}: is a directory; must be a file name such as run.npz")
    extra = [(o, v) for o, v in (("--write-traffic", args.write_traffic), ("--write-profile", args.write_profile)) if v]
    for option, value in extra:
        _output_path(option, value, "file.csv")
    traffic = profile = None
    if args.traffic:
        from . import traffic as traffic_mod
        traffic = traffic_mod.read_csv(args.traffic)
    if args.roughness:
        from . import roughness
        profile = roughness.read_csv(args.roughness)
    if traffic is None:
        traffic = simulation.default_traffic(params)
    if profile is None:
        profile = simulation.default_profile(params)
    ns = simulation.n_samples(params, traffic, args.duration)
    n_ch = len(params.instrumented.positions_m) + 2 * len(params.bridge_x_m)
    plausibility.check_record_size(ns, n_ch, "--duration" if args.duration else "record length (s)",
                                   args.duration or round((ns - 1) * params.integration.dt_s, 6))
    progress = (not args.quiet) and sys.stderr.isatty()
    t0 = time.perf_counter()
    rec = simulation.simulate(params, traffic, profile, duration_s=args.duration, progress=progress)
    elapsed = time.perf_counter() - t0
    written: list[Path] = []  # everything is computed: now write, and undo on failure
    try:
        written.append(rec.save(out))
        if args.write_traffic:
            from . import traffic as traffic_mod
            written.append(Path(traffic_mod.write_csv(traffic, args.write_traffic) or args.write_traffic))
        if args.write_profile:
            from . import roughness
            written.append(Path(roughness.write_csv(profile, args.write_profile) or args.write_profile))
    except BaseException:
        for p in written:
            p.unlink(missing_ok=True)
        raise
    if not args.quiet:
        print(f"vbi: wrote {written[0]}: {rec.n_samples} samples at {rec.fs:g} Hz ({rec.duration_s:.1f} s), "
              f"{rec.vehicle_acc.shape[1]} instrumented vehicles, {len(traffic)} moving vehicles, "
              f"roughness {params.roughness.iso_class}, seed {params.seed}; {elapsed:.1f} s", file=sys.stderr)
    return 0


# ----------------------------------------------------------------------------- identify
def _add_identify_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("record", metavar="FILE",
                   help="record: RUN.npz (vbi simulate), UFF dataset 58 (.uff/.unv) or CSV (time_s,<x1>,<x2>,...)")
    p.add_argument("--params", default=None, metavar="PARAMS.yaml",
                   help="bridge (reference modes) and instrumented vehicle (rest test) of a UFF/CSV record")
    p.add_argument("--deck", action="store_true",
                   help="identify the deck's channels (direct measurement: a RUN.npz, or a file of `vbi export "
                        "--bridge`) instead of the instrumented vehicles'")
    p.add_argument("--sensor-x", type=float, nargs="+", default=None, metavar="X",
                   help="sensor positions along the bridge, m, one per channel (replace the file's)")
    p.add_argument("--vehicle-band", type=float, nargs=2, default=None, metavar=("F1", "F2"),
                   help="band (Hz) of the parked vehicle's own mode, set aside (instead of the rest test)")
    p.add_argument("--method", dest="methods", action="extend", nargs="+", default=None, metavar="METHOD",
                   choices=("fdd", "efdd", "ssi"),
                   help="identification methods: fdd, efdd, ssi (several, e.g. --method fdd ssi, or repeated; "
                        "default fdd)")
    p.add_argument("--noise", type=float, nargs="+", action="extend", default=None, metavar="P",
                   help="noise levels p added (0.1 = 10 %%; several, or repeated; default: the settings' for "
                        "RUN.npz or with --params, else 0)")
    p.add_argument("--seed", type=int, default=None, help="noise seed (default: the record's or --params' seed)")
    p.add_argument("--out", default=None, metavar="TABLE.csv", help="write the long-format result table")
    p.add_argument("--settings", default=None, metavar="YAML",
                   help="identification settings (default parameters/identification.yaml)")
    p.add_argument("--paper", default=None, metavar="YAML",
                   help="published results to compare with (default parameters/paper_results.yaml; "
                        "a RUN.npz is compared by default, a field record only with --paper)")


def _cmd_identify(args) -> int:
    """Identify a record at the noise levels; print the table (Tables 6-7 next to the paper's for
    a RUN.npz); write --out.  Everything is read and checked before anything is written."""
    from .oma.noise import check_noise_levels
    from .oma.settings import load_settings
    if args.seed is not None:
        validate.integer("--seed", args.seed, lo=0)
    levels = None if args.noise is None else check_noise_levels(args.noise, "--noise")
    out = None if args.out is None else _output_path("--out", args.out, "table.csv")
    settings = load_settings(args.settings)
    path = str(args.record)
    run_npz = Path(path).suffix.lower() == ".npz"
    study = run_npz and not (args.params or args.sensor_x or args.vehicle_band or args.deck)
    if study:
        from .oma.study import identify_record
        from .field_identification import check_methods
        from .record import Record
        methods = check_methods(args.methods)
        damping = bool(set(methods.get("methods", ())) - {"fdd"})   # next to the coupled system's
        table = identify_record(Record.load(path), noise_levels=levels, seed=args.seed, settings=settings,
                                source=path, reference_damping=damping, **methods)
    else:
        from . import fieldio
        from .field_identification import identify_field
        from .record import Record, record_parameters
        params, seed = None, args.seed
        run = Record.load(path) if run_npz else None     # read once: channels and parameters
        if args.params:
            from .parameters import load
            params = load(args.params)
        elif run is not None:     # a RUN.npz read as a field record keeps its own bridge, vehicle and seed
            params = record_parameters(run, path)
            seed = int(run.seed) if seed is None else seed     # as identify_record
        if run is None:
            rec = fieldio.read_record(path, deck=args.deck)
        else:
            rec = fieldio.from_run(run, deck=args.deck, source=path)
        if args.sensor_x is not None:
            try:
                rec = rec.with_positions(args.sensor_x)
            except ParameterError:
                validate.fail("--sensor-x", args.sensor_x, f"{rec.acc.shape[1]} finite positions in metres, one per "
                              f"channel of {path} ({', '.join(rec.names)})")
        table = identify_field(rec, settings=settings, params=params, noise_levels=levels, seed=seed,
                               vehicle_band_hz=args.vehicle_band, methods=args.methods)
    if study or args.paper:
        from .oma.paper import format_comparison, load_paper_results
        text = format_comparison(table, load_paper_results(args.paper))
    else:
        from .field_identification import format_field
        text = format_field(table, rec.names)
    if out is not None:
        table.to_csv(out)
    sys.stdout.write(text)  # data on stdout, messages on stderr
    if out is not None:
        print(f"vbi: wrote {out}", file=sys.stderr)
    return 0


def _output_path(option: str, value: str, example: str) -> Path:
    """An output file name the user gave: not a folder, its folder exists."""
    p = Path(value)
    if p.is_dir():
        raise ParameterError(f"{option} = {value}: is a directory; must be a file name such as {example}")
    if not p.parent.is_dir():
        raise ParameterError(f"{option} = {value}: folder {p.parent} does not exist; must be a file in an existing "
                             "folder")
    return p


# ----------------------------------------------------------------------------- export
def _cmd_export(args) -> int:
    """Write a RUN.npz's vehicle (and with --bridge deck) channels as UFF58 or CSV."""
    from . import fieldio
    validate.choice("--format", args.format, ("uff", "csv"), none=True)
    fmt = args.format or {".uff": "uff", ".unv": "uff", ".csv": "csv"}.get(Path(args.out).suffix.lower())
    if fmt is None:
        raise ParameterError(f"--out = {args.out}: give --format uff|csv or a .uff/.unv/.csv suffix")
    out = _output_path("--out", args.out, "run.uff" if fmt == "uff" else "run.csv")
    path = fieldio.export_run(args.run, out, fmt=fmt, bridge=args.bridge, binary=not args.ascii)
    print(f"wrote {path}", file=sys.stderr)
    return 0


def _add_export_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("run", metavar="RUN.npz", help="record written by `vbi simulate`")
    p.add_argument("--format", default=None, choices=("uff", "csv"),
                   help="UFF dataset 58 (ARTeMIS, MACEC, pyOMA2) or CSV (default: from --out's suffix)")
    p.add_argument("--out", required=True, metavar="FILE", help="file to write (.uff/.unv or .csv)")
    p.add_argument("--bridge", action="store_true", help="also the deck's channels (bridge_acc at bridge_x)")
    p.add_argument("--ascii", action="store_true", help="UFF as ASCII 58 (12 digits) instead of binary 58b (exact)")


# ----------------------------------------------------------------------------- cache
def _cmd_cache(args) -> int:
    """``vbi cache info`` / ``vbi cache prune [--max-size SIZE]``."""
    import time
    from . import cache
    if args.action == "prune":
        limit = cache.max_size_bytes() if args.max_size is None else cache.parse_size(args.max_size)
        removed = cache.prune(limit, cache_dir=args.dir)
        freed = sum(e.size_bytes for e in removed)
        print(f"vbi cache: removed {len(removed)} entr{'y' if len(removed) == 1 else 'ies'} "
              f"({freed / 1e6:.1f} MB), least recently used first", file=sys.stderr)
    d = cache.info(args.dir)
    if args.json:
        json.dump(d, sys.stdout, indent=1)
        sys.stdout.write("\n")
        return 0
    cap = "none" if d["max_size_bytes"] is None else f"{d['max_size_bytes'] / 1e6:.1f} MB"

    def when(t):
        return "-" if t is None else time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(t))
    print(f"folder      {d['dir']}\nentries     {d['entries']}\nsize        {d['size_bytes'] / 1e6:.1f} MB\n"
          f"cap         {cap} (${d['max_size_variable']})\nleast used  {when(d['oldest_use'])}\n"
          f"last used   {when(d['newest_use'])}")
    return 0


def _add_cache_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("action", choices=("info", "prune"), help="show the cache, or remove least recently used entries")
    p.add_argument("--max-size", default=None, metavar="SIZE",
                   help="prune to at most SIZE (e.g. 500M, 2G; 0 empties; default $VBI_CACHE_MAX_SIZE or 2G)")
    p.add_argument("--dir", default=None, help="cache folder (default $VBI_CACHE_DIR, else <repo>/.cache/vbi)")
    p.add_argument("--json", action="store_true", help="print JSON")


# ----------------------------------------------------------------------------- parser
class UsageError(VbiError):
    """A command line argparse rejects (unknown option, bad choice, missing argument)."""


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage mistake is one ``vbi: error:`` line (via :class:`UsageError`)."""

    def error(self, message: str):
        raise UsageError(f"{self.prog}: {message} (see `{self.prog} --help`)")


def build_parser() -> argparse.ArgumentParser:
    """The ``vbi`` argument parser; each subcommand's ``func`` runs it on the parsed arguments."""
    ap = _Parser(prog="vbi", description=(
        "Vehicle-bridge interaction and output-only modal identification from instrumented "
        "vehicles parked on a bridge (Ercolessi et al. 2021)."))
    ap.add_argument("--version", action="version", version=f"vbi {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("modes", help="natural frequencies and mode shapes of the bridge")
    _add_param_args(p)
    p.add_argument("--n-modes", type=int, default=None, help="number of modes (default: integration.modes_of_interest)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=_cmd_modes)

    p = sub.add_parser("simulate", help="simulate traffic on the bridge and record the instrumented vehicles")
    _add_param_args(p)
    p.add_argument("--out", required=True, metavar="RUN.npz", help="record file to write")
    p.add_argument("--seed", type=int, default=None, help="traffic/roughness seed (overrides the file)")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="record length in s (default: until the last vehicle has left)")
    p.add_argument("--traffic", metavar="TRAFFIC.csv", help="replay this vehicle list instead of random traffic")
    p.add_argument("--roughness", metavar="PROFILE.csv", help="use this road profile (x_m,r_m)")
    p.add_argument("--write-traffic", metavar="CSV", help="also write the traffic used")
    p.add_argument("--write-profile", metavar="CSV", help="also write the road profile used")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no summary")
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser("identify", help="identify the modes of a record (RUN.npz, UFF58, CSV) at noise levels")
    _add_identify_args(p)
    p.set_defaults(func=_cmd_identify)

    p = sub.add_parser("export", help="write a RUN.npz's channels as UFF dataset 58 or CSV")
    _add_export_args(p)
    p.set_defaults(func=_cmd_export)
    try:
        from . import sweep
        p = sub.add_parser("sweep", help="run a chapter notebook over a parameter grid (papermill)")
        sweep.add_arguments(p)
        p.set_defaults(func=sweep.main)
    except ImportError:  # pragma: no cover
        pass
    p = sub.add_parser("cache", help="size of the simulation cache; prune it (least recently used first)")
    _add_cache_args(p)
    p.set_defaults(func=_cmd_cache)
    from . import bench
    p = sub.add_parser("bench", help="measure the simulator and FDD speed and memory")
    bench.add_arguments(p)
    p.set_defaults(func=bench.main)
    return ap


def _quiet_stdout() -> None:
    """Point stdout at /dev/null so the interpreter's final flush cannot fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # no real stdout (pytest capture)
        pass


def main(argv: list[str] | None = None) -> int:
    """Run ``vbi ARGV...``; the exit status (0, 1 for a sweep with failed points, 2 for a user
    mistake, reported as one ``vbi: error: ...`` line on stderr, 130 when interrupted)."""
    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args) or 0)
    except BrokenPipeError:  # e.g. `vbi modes ... | head -1`: the reader has gone, not an error
        _quiet_stdout()
        return 0
    except VbiError as exc:
        print(f"vbi: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # unwritable output, missing input given by the user
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"vbi: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("vbi: interrupted", file=sys.stderr)
        return 130
