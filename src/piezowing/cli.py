"""Command-line interface: ``piezowing run CASE -o OUT.nc`` and friends.

Exit codes: 0 done, 2 bad input (case file or arguments), 1 failed solve.
"""

from __future__ import annotations

import functools
import json
import sys
import warnings
from pathlib import Path
from typing import Optional

import typer

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="piezowing: flexible wings with piezoelectric energy harvesters (strain-based nonlinear beam).",
)


def _doc(f):
    """Join the lines of each docstring paragraph so --help reflows them to the terminal width."""
    import inspect
    import re

    if f.__doc__:
        f.__doc__ = re.sub(r"(?<!\n)\n(?!\n)", " ", inspect.cleandoc(f.__doc__))
    return f


EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
# a run stopped by a signal exits 128 + its number (130 Ctrl-C, 143 SIGTERM, 129 SIGHUP)


def _show_warning(seen: set):
    def show(message, category, filename, lineno, file=None, line=None):  # noqa: ARG001 - warnings API
        text = str(message)
        if text not in seen:
            seen.add(text)
            typer.echo(f"warning: {text}", err=True)

    return show


def _command(name: str | None = None):
    """Register a command whose user-facing failures are one line each, never a traceback.

    Bad input (a case, an argument, an output path) exits 2 with the field and the reason; a
    signal before a result exists exits 128 + its number saying that nothing was written (the
    commands that compute keep partial results themselves); warnings print as one line
    ``warning: ...`` each, and NumPy's floating-point RuntimeWarnings (overflow on absurd
    inputs, which the solvers' own checks report) are not shown.
    """

    def register(f):
        f = _doc(f)

        @functools.wraps(f)
        def guarded(*args, **kwargs):
            # the imports inside the try: a Ctrl-C while they load is reported like any other
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("always", UserWarning)  # piezowing's own warnings (deduplicated)
                    warnings.simplefilter("ignore", RuntimeWarning)
                    warnings.simplefilter("ignore", ResourceWarning)  # e.g. a file left open by an interrupt
                    warnings.showwarning = _show_warning(set())
                    return f(*args, **kwargs)
            except KeyboardInterrupt as err:
                from .interrupts import exit_code, signal_name, signal_of

                sig = signal_of(err)
                typer.echo(
                    f"error: interrupted ({signal_name(sig)}) before a result was computed; nothing was written",
                    err=True,
                )
                raise typer.Exit(exit_code(sig))
            except ValueError as err:
                from pydantic import ValidationError

                from .case import CaseError, format_validation_error
                from .output import OutputPathError

                if isinstance(err, (CaseError, OutputPathError)):
                    typer.echo(f"error: {err}", err=True)
                    raise typer.Exit(EXIT_BAD_INPUT)
                if isinstance(err, ValidationError):
                    typer.echo(f"error: invalid input:\n{format_validation_error(err)}", err=True)
                    raise typer.Exit(EXIT_BAD_INPUT)
                raise

        return app.command(name)(guarded)

    return register


def _check_output(path: Path, case: str | None = None) -> Path:
    """The result file ``path`` checked before any computation (exit 2 with the reason)."""
    from .output import check_output_file

    return check_output_file(path, inputs=[case] if case is not None else [], what="-o/--output")


def _checkpointing(case, output: Path, resume: bool, every_s: float):
    """(path, snapshot to resume from or None, checkpoint writer or None) of a ``run``: a dynamic
    run at a fixed step writes ``OUTPUT.checkpoint.npz`` (atomically) every ``every_s`` seconds
    of wall time, tagged with the case's YAML text; ``--resume`` reads it back, after checking
    that it is this case's (exit 2 otherwise)."""
    import hashlib
    import io
    import math

    import numpy as np

    from .case import case_to_yaml
    from .output import write_atomic

    an = case.analysis
    fixed = an.kind == "dynamic" and an.step_control is None and an.steady_state is None
    if not (every_s >= 0 and math.isfinite(every_s)):
        typer.echo(f"error: --checkpoint-every: must be a finite number of seconds >= 0, got {every_s}", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    path = output.with_name(output.name + ".checkpoint.npz")
    tag = np.frombuffer(hashlib.sha1(case_to_yaml(case).encode()).hexdigest().encode(), dtype=np.uint8)
    snapshot = None
    if resume:
        if not fixed:
            typer.echo(
                "error: --resume: only a dynamic analysis at a fixed step (no step_control, no steady_state) "
                "can be resumed",
                err=True,
            )
            raise typer.Exit(EXIT_BAD_INPUT)
        if not path.exists():
            typer.echo(f"error: --resume: no checkpoint {path} to resume from", err=True)
            raise typer.Exit(EXIT_BAD_INPUT)
        try:
            with np.load(path) as f:
                snapshot = {k: f[k] for k in f.files}
        except (OSError, ValueError) as err:
            typer.echo(f"error: --resume: the checkpoint {path} cannot be read ({err})", err=True)
            raise typer.Exit(EXIT_BAD_INPUT)
        if not np.array_equal(snapshot.pop("case_sha1", np.zeros(0, np.uint8)), tag):
            typer.echo(
                f"error: --resume: the checkpoint {path} is of another case (or another version of it)", err=True
            )
            raise typer.Exit(EXIT_BAD_INPUT)
    if not fixed or every_s == 0:
        return (path if resume else None), snapshot, None

    def write(snap: dict) -> None:
        buf = io.BytesIO()
        np.savez(buf, case_sha1=tag, **snap)
        write_atomic(path, buf.getbuffer())

    return path, snapshot, write


def _save(ds, output: Path) -> None:
    """Write a result atomically, or exit 1 saying that any previous file is unchanged."""
    from . import results

    try:
        results.save(ds, output)
    except OSError as err:
        typer.echo(
            f"error: cannot write {output}: {err.strerror or err}; any previous file of that name is "
            "unchanged and no partial file was left",
            err=True,
        )
        raise typer.Exit(EXIT_FAILED)


def _late_signal(stop, output) -> int:
    """Exit code for a signal that came after the computation had finished (the result is
    complete and was written whole), else 0."""
    from .interrupts import exit_code, signal_name

    if stop.requested:
        typer.echo(
            f"warning: {signal_name(stop.signum)} received after the computation finished; "
            f"the complete result is in {output}",
            err=True,
        )
        return exit_code(stop.signum)
    return 0


def _load(case: str):
    from .case import CaseError, load_case

    try:
        return load_case(case)
    except CaseError as err:
        typer.echo(f"error: invalid case {case!r}:\n{err}", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    except (OSError, UnicodeDecodeError) as err:
        typer.echo(f"error: cannot read case {case!r}: {err}", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)


def _load_result(path: Path):
    """Open a result netCDF file, or exit 2 with the reason."""
    from . import results

    if not Path(path).is_file():
        typer.echo(f"error: result file {str(path)!r} does not exist", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    try:
        return results.load(path)
    except Exception as err:  # noqa: BLE001 - any reader failure is bad input here
        typer.echo(f"error: cannot read {str(path)!r} as a piezowing result (netCDF): {err}", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)


def _progress_factory(quiet: bool, t_end: float):
    if quiet:
        return None, None
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    prog = Progress(
        TextColumn("[bold]t = {task.fields[t]:.3f} s"),
        BarColumn(),
        TextColumn("{task.fields[rate]:.0f} steps/s"),
        TimeRemainingColumn(),
        transient=True,
    )
    task = prog.add_task("run", total=1.0, t=0.0, rate=0.0)

    def cb(t, rate, done, total):
        prog.update(task, completed=done / total, t=t, rate=rate)

    return prog, cb


@_command()
def run(
    case: str = typer.Argument(..., help="YAML case file or built-in case name (see 'piezowing cases')"),
    output: Path = typer.Option(
        Path("out.nc"), "-o", "--output", help="netCDF file to write (.nc; folders are created)"
    ),
    resume: bool = typer.Option(
        False,
        "--resume",
        help="go on from the checkpoint OUTPUT.checkpoint.npz a killed or stopped dynamic run left",
    ),
    checkpoint_every: float = typer.Option(
        10.0,
        "--checkpoint-every",
        metavar="SECONDS",
        help="a dynamic run (fixed step) writes OUTPUT.checkpoint.npz this often (wall time; 0: never)",
    ),
    quiet: bool = typer.Option(
        False, "--quiet", "-q", help="no progress bar or summary (errors and warnings still go to stderr)"
    ),
):
    """Run a case's analysis and write the results (an xarray Dataset) to a netCDF file.

    The analysis (static, modal, dynamic, frequency response, flutter, flutter map or continuation) is chosen by the case's
    'analysis.kind'. The output path is checked before the run starts, and the file is written
    atomically (a failed write leaves any previous file intact). A dynamic run shows a progress bar (unless --quiet). If it stops
    early (Newton failure, non-finite state, Ctrl-C, SIGTERM or SIGHUP) what was computed, up to
    the last accepted step, is still written, with attrs complete = 0 and the reason in attrs
    status; so is a flutter sweep that stops early (the speeds computed, or the bracket of a
    refinement cut short). A run whose energy balance does not close is flagged (attrs energy_balance_ok = 0,
    a warning; exit 1 when its measure exceeds 0.25). A dynamic run at a fixed step writes
    OUTPUT.checkpoint.npz every --checkpoint-every seconds of wall time; after a kill,
    --resume goes on from it to the result the uninterrupted run gives.

    Exit codes: 0 done, 2 bad input, 1 failed or incomplete solve, 128 + N stopped by signal N
    (130 Ctrl-C, 143 SIGTERM, 129 SIGHUP).
    """
    from . import api
    from .interrupts import exit_code, stop_requests
    from .results import ENERGY_BALANCE_FAIL
    from .solvers.common import SolverError

    c = _load(case)
    output = _check_output(output, case)
    t_end = getattr(c.analysis, "t_end_s", 0.0)
    ckpt_path, snapshot, ckpt = _checkpointing(c, output, resume, checkpoint_every)
    prog, cb = _progress_factory(quiet or c.analysis.kind != "dynamic", t_end)
    # a signal before the time loop raises (nothing computed); from the loop on it is held and
    # the loop stops at its next chunk, keeping what it computed, until the result is written
    with stop_requests(defer=False, latch=True) as stop:
        try:
            kw = {}
            if ckpt is not None or snapshot is not None:  # a dynamic run at a fixed step
                kw = dict(checkpoint=ckpt, checkpoint_every_s=checkpoint_every, resume=snapshot)
            if prog is not None:
                with prog:
                    ds = api.run(c, progress=cb, **kw)
            else:
                ds = api.run(c, **kw)
        except SolverError as err:
            typer.echo(f"error: solve failed: {err}", err=True)
            if err.partial is not None:
                typer.echo("(a static solve has no history to keep: nothing was written)", err=True)
            raise typer.Exit(EXIT_FAILED)
        except ValueError as err:
            typer.echo(f"error: {err}", err=True)
            raise typer.Exit(EXIT_BAD_INPUT)
        stop.defer = True  # the result exists: from here on a signal never loses it
        _save(ds, output)
        if ckpt_path is not None and int(ds.attrs.get("complete", 1)):
            ckpt_path.unlink(missing_ok=True)  # done: nothing to resume
    if not quiet:
        _summary(ds, output)
    if ds.attrs.get("analysis") == "flutter" and not ds.attrs.get("complete", 1):
        _flutter_incomplete(ds, output)
    if ds.attrs.get("analysis") == "flutter_map" and not ds.attrs.get("complete", 1):
        from .interrupts import exit_code

        typer.echo(
            f"warning: flutter map incomplete ({ds.attrs.get('status')}); the values computed are written to "
            f"{output} (attrs complete = 0)",
            err=True,
        )
        sig = int(ds.attrs.get("stop_signal", 0))
        raise typer.Exit(exit_code(sig) if sig else EXIT_FAILED)
    if ds.attrs.get("analysis") == "continuation" and not ds.attrs.get("complete", 1):
        typer.echo(
            f"warning: continuation incomplete ({ds.attrs.get('status')}); the points traced are written "
            f"to {output} (attrs complete = 0)",
            err=True,
        )
        raise typer.Exit(EXIT_FAILED)
    if ds.attrs.get("analysis") == "dynamic" and not ds.attrs.get("complete", 1):
        t_last = float(ds["time"].values[-1]) if ds.sizes.get("time", 0) else float("nan")
        typer.echo(
            f"warning: run incomplete ({ds.attrs.get('status')}); partial results up to t = {t_last:.6g} s "
            f"written to {output} (attrs complete = 0)",
            err=True,
        )
        sig = int(ds.attrs.get("stop_signal", 0))
        raise typer.Exit(exit_code(sig) if sig else EXIT_FAILED)
    code = _late_signal(stop, output)
    if code:
        raise typer.Exit(code)
    if float(ds.attrs.get("energy_balance_relative", 0.0)) > ENERGY_BALANCE_FAIL:
        typer.echo(
            f"error: the energy balance residual is {ds.attrs['energy_balance_relative']:.3g} of the energy "
            f"exchanged (above {ENERGY_BALANCE_FAIL}): the result written to {output} is not trustworthy",
            err=True,
        )
        raise typer.Exit(EXIT_FAILED)


def _summary(ds, output):
    kind = ds.attrs.get("analysis")
    typer.echo(f"{ds.attrs.get('case_name')}: {kind} analysis -> {output}")
    if kind == "frequency_response":
        from .frf import summary_line

        typer.echo(summary_line(ds))
    if kind == "static":
        tip = ds["tip_position"].values
        typer.echo(f"  tip position [m]: x={tip[0]:.6g} y={tip[1]:.6g} z={tip[2]:.6g}")
    elif kind == "modal":
        for m, f in enumerate(ds["frequency"].values):
            lab = f"  {ds['mode_label'].values[m]}" if "mode_label" in ds else ""
            typer.echo(f"  mode {m + 1:2d}: {f:12.5f} Hz{lab}")
    elif kind == "dynamic":
        tip = ds["tip_position"].values[-1]
        typer.echo(f"  {ds.attrs['steps']} steps in {ds.attrs['wall_time_s']:.2f} s; final tip z = {tip[2]:.6g} m")
        if ds.sizes.get("port", 0):
            typer.echo(
                f"  energy to loads: {float(ds['energy_to_loads'][-1]):.4g} J; "
                f"energy balance residual: {float(abs(ds['energy_balance_residual']).max()):.3g} J"
            )
        for line in _damping_lines(ds.attrs):
            typer.echo(line)
        if "settled" in ds.attrs:
            if int(ds.attrs["settled"]):
                typer.echo(
                    f"  steady state after {int(ds.attrs['cycles'])} cycles at t = {float(ds.attrs['settling_time_s']):.4g} s: "
                    f"tip amplitude {float(ds.attrs['steady_tip_amplitude_m']):.4g} m, "
                    f"voltage RMS {_fmt_list(ds.attrs.get('steady_voltage_rms_V'))} V"
                )
            else:
                typer.echo("  no steady state within t_end_s (attrs settled = 0)")
        if ds.attrs.get("gust_band_note"):
            typer.echo(f"  gust: {ds.attrs['gust_band_note']}")
    elif kind == "flutter":
        for line in _flutter_lines(ds):
            typer.echo(f"  {line}")
        import numpy as np

        bad = list(np.atleast_1d(ds.attrs.get("failed_speeds_m_s", [])))
        if bad:
            typer.echo(_failed_line([float(u) for u in bad]), err=True)
    elif kind == "flutter_map":
        for line in _flutter_map_lines(ds):
            typer.echo(f"  {line}")
    elif kind == "continuation":
        name = ds.attrs.get("parameter")
        p = ds[name].values
        if p.size:
            typer.echo(f"  {p.size} equilibria, {name} from {p[0]:g} to {p[-1]:g}; {ds.attrs.get('status')}")
        typer.echo(
            f"  folds at {name} = {ds.attrs.get('folds')}; stability changes {ds.attrs.get('stability_changes')}"
        )


def _flutter_map_lines(ds) -> list[str]:
    """Summary of a flutter map: per parameter value the flutter speed and frequency and the
    divergence speed (or none in the speed range, or the sweep failed)."""
    import math

    p = ds.attrs.get("parameter")
    U = ds["speed"].values
    rng = f"{U[0]:g}-{U[-1]:g} m/s" if U.size else "the range"
    lines = []
    for j, val in enumerate(ds[p].values):
        if int(ds["sweep_failed"].values[j]):
            lines.append(f"{p} = {val:g}: sweep failed")
            continue
        uf, ff = float(ds["flutter_speed"].values[j]), float(ds["flutter_frequency"].values[j])
        ud = float(ds["divergence_speed"].values[j])
        fl = f"flutter {uf:.4f} m/s ({ff:.4f} Hz)" if math.isfinite(uf) else f"no flutter in {rng}"
        dv = f"divergence {ud:.4f} m/s" if math.isfinite(ud) else "no divergence"
        lines.append(f"{p} = {val:g}: {fl}, {dv}")
    return lines


def _failed_line(speeds) -> str:
    """The one line naming the speeds of a flutter sweep whose equilibrium solve failed."""
    return (
        f"warning: static equilibrium solve failed at {len(speeds)} speed{'s' if len(speeds) > 1 else ''}: "
        f"{', '.join(f'{u:g}' for u in speeds)} m/s (eigenvalues NaN there; the sweep went on from the last "
        "good equilibrium)"
    )


def _flutter_lines(ds) -> list[str]:
    """Summary of a flutter dataset: flutter speed and frequency, divergence speed, or none in range."""
    import math

    U = ds["speed"].values
    uf = float(ds.attrs.get("flutter_speed_m_s", math.nan))
    ud = float(ds.attrs.get("divergence_speed_m_s", math.nan))
    tol = float(ds.attrs.get("tolerance_rel", 1e-3))
    lines = []
    if math.isfinite(uf):
        how = (
            f"refined to {tol:g} of the speed"
            if int(ds.attrs.get("flutter_refined", 0))
            else "not refined: grid bracket midpoint"
        )
        lines.append(f"flutter speed: {uf:.4f} m/s ({how})")
        lines.append(f"flutter frequency: {float(ds.attrs['flutter_frequency_hz']):.4f} Hz")
    elif U.size:
        lines.append(f"no flutter between {U[0]:g} and {U[-1]:g} m/s")
    if math.isfinite(ud):
        if int(ds.attrs.get("divergence_refined", 0)):
            lines.append(f"divergence speed: {ud:.4f} m/s (refined to {tol:g} of the speed)")
        else:
            lines.append(f"divergence at or below: {ud:.4f} m/s (unstable at that speed of the sweep)")
    elif U.size:
        lines.append(f"no divergence between {U[0]:g} and {U[-1]:g} m/s")
    return lines


def _flutter_incomplete(ds, output) -> None:
    """Exit for a flutter sweep that stopped early (its partial dataset was written)."""
    from .interrupts import exit_code

    typer.echo(
        f"warning: sweep incomplete ({ds.attrs.get('status')}); {ds.sizes.get('speed', 0)} speeds computed, "
        f"written to {output} (attrs complete = 0)",
        err=True,
    )
    sig = int(ds.attrs.get("stop_signal", 0))
    raise typer.Exit(exit_code(sig) if sig else EXIT_FAILED)


@_command()
def cases(
    show: Optional[str] = typer.Option(
        None, "--show", metavar="NAME", help="print the built-in case NAME as YAML (a start for a case of your own)"
    ),
):
    """List the built-in cases, one per line: name, then description; or print one with --show.

    'piezowing cases --show seed_wing_static > my_case.yaml' copies a built-in case, comments
    included, to edit.
    """
    from .case import builtin_case_text, builtin_cases, load_case

    if show is not None:
        typer.echo(builtin_case_text(show), nl=False)  # CaseError (with a close-name hint): exit 2
        return
    for name in builtin_cases():
        c = load_case(name)
        typer.echo(f"{name}\t{c.description}")


@_command()
def validate(case: str = typer.Argument(..., help="YAML case file or built-in case name")):
    """Check a case file against the schema; print every error with its field path.

    A valid case prints one line of its size, then one line per electrical port: its name,
    capacitance C_p (F), the norm of its coupling vector B (charge per unit strain: C for eps_x,
    C m for curvatures) and the sum of B's flat-bending (kappa_y) entries (C m).
    """
    from .build import build_model
    from .case import CaseError

    c = _load(case)
    try:
        m = build_model(c)
    except (CaseError, ValueError) as err:
        typer.echo(f"error: invalid case {case!r}:\n{err}", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    typer.echo(f"{case}: valid ({c.analysis.kind} analysis, {m.n_elements} elements, {m.n_ports} electrical ports)")
    for line in _port_lines(m):
        typer.echo(line)
    for line in _damping_lines(m.meta):
        typer.echo(line)
    if m.meta.get("gust_band_note"):
        typer.echo(f"  gust: {m.meta['gust_band_note']}")


def _damping_lines(meta) -> list[str]:
    """The Rayleigh coefficients a case's modal damping ratios were converted to (beam.damping)."""
    if "damping_alpha_1_s" not in meta:
        return []
    line = (
        f"  damping: Rayleigh alpha = {meta['damping_alpha_1_s']:.4g} 1/s, mu = {meta['damping_mu_s']:.4g} s, "
        f"matched at {_fmt_list(meta.get('damping_frequencies_hz'))} Hz to zeta = {_fmt_list(meta.get('damping_ratios'))}"
    )
    out = [line]
    if meta.get("damping_note") and float(meta["damping_alpha_1_s"]) == 0.0:  # one ratio: says what it means
        out.append(f"  damping: {meta['damping_note']}")
    return out


def _fmt_list(vals) -> str:
    import numpy as np

    return ", ".join(f"{float(v):.4g}" for v in np.atleast_1d(vals)) if vals is not None else "?"


def _port_lines(model) -> list[str]:
    """One line per electrical port: name, capacitance C_p, |B| and the sum of B's flat-bending entries."""
    import numpy as np

    cir = model.arrays.circuit
    out = []
    for p, port in enumerate(model.ports):
        B = np.asarray(cir.port_B[p], float)
        out.append(
            f"  port {port.name}: C_p = {cir.port_Cp[p]:.6g} F, |B| = {np.linalg.norm(B):.6g}, "
            f"sum of B over kappa_y (flat bending) = {B[2::4].sum():.6g} C m"
        )
    return out


@_command()
def modes(
    case: str = typer.Argument(..., help="YAML case file or built-in case name"),
    n_modes: int = typer.Option(10, "--n-modes", "-n", min=1, help="number of modes"),
    circuit: str = typer.Option("short", help="harvester boundary condition: short or open"),
    about: str = typer.Option("static", help="linearize about 'static' equilibrium or 'undeformed' state"),
):
    """Print the natural frequencies of a case's structure, each mode's label and, with
    harvesters, its coupling coefficient k^2 (the case's analysis section is ignored).

    One line per mode, tab-separated: mode number (from 1), frequency (Hz), label, and, when the
    case has electrical ports, k^2=... . The label is the strain component with the largest
    part of the mode's strain energy (flat bending, chordwise bending, torsion, extension; the
    fractions are the energy_fraction variable of a modal result). k^2 = (omega_oc^2 -
    omega_sc^2) / omega_sc^2 is the electromechanical coupling coefficient from the short- and
    open-circuit modes. In a modal result file the 'mode' dimension counts from 0 and its
    'mode_number' coordinate from 1, as printed here.
    """
    from . import api
    from .case import ModalAnalysis
    from .solvers.common import SolverError

    c = _load(case)
    if circuit not in ("short", "open") or about not in ("static", "undeformed"):
        typer.echo("error: --circuit must be short|open and --about static|undeformed", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    c2 = c.model_copy(update={"analysis": ModalAnalysis(n_modes=n_modes, circuit=circuit, about=about)})
    try:
        ds = api.run(c2)
    except SolverError as err:
        typer.echo(f"error: the static equilibrium to linearize about failed: {err} (try --about undeformed)", err=True)
        raise typer.Exit(EXIT_FAILED)
    ports = ds.sizes.get("port", 0) > 0
    for m, f in enumerate(ds["frequency"].values):
        line = f"{int(ds['mode_number'][m])}\t{f:.6f}\t{ds['mode_label'].values[m]}"
        if ports:
            line += f"\tk^2={float(ds['coupling_k2'][m]):.4g}"
        typer.echo(line)
    if "aerodynamics" in ds.attrs:
        typer.echo(f"note: {json.loads(ds.attrs['aerodynamics'])}", err=True)


def _parse_resistances(text: str) -> list[float]:
    """--resistances R1,R2,...: positive finite ohms, each once (exit 2 naming the option)."""
    import math

    try:
        vals = [float(p) for p in text.split(",") if p.strip()]
    except ValueError:
        vals = None
    if not vals:
        typer.echo(
            f"error: --resistances {text!r}: expected comma-separated resistances in ohm, e.g. 1e3,1e4,1e5", err=True
        )
        raise typer.Exit(EXIT_BAD_INPUT)
    bad = [v for v in vals if not (math.isfinite(v) and v > 0)]
    if bad:
        typer.echo(
            f"error: --resistances {text!r}: resistances must be positive and finite (ohm), got {bad[0]:g}", err=True
        )
        raise typer.Exit(EXIT_BAD_INPUT)
    if len(set(vals)) != len(vals):
        typer.echo(f"error: --resistances {text!r}: lists a resistance twice", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    return vals


def _frf_range(c, f_from, f_to, n):
    """The frequency range of ``piezowing frf``: the options, the case's own analysis or 0.5 to 2
    times the first short-circuit frequency (about the undeformed state)."""
    import math

    for name, v in (("--from", f_from), ("--to", f_to)):
        if v is not None and not (math.isfinite(v) and v > 0):
            typer.echo(f"error: {name} {v:g}: frequencies must be positive and finite (Hz)", err=True)
            raise typer.Exit(EXIT_BAD_INPUT)
    if f_from is None and f_to is None and n is None and c.analysis.kind == "frequency_response":
        return c.analysis.frequency_hz
    if f_from is None or f_to is None:
        from . import api
        from .case import ModalAnalysis

        ds = api.run(c.model_copy(update={"analysis": ModalAnalysis(n_modes=1, about="undeformed")}))
        f1 = float(ds["frequency"].values[0])
        f_from = 0.5 * f1 if f_from is None else f_from
        f_to = 2.0 * f1 if f_to is None else f_to
    if not f_to > f_from:
        typer.echo(f"error: --to ({f_to:g} Hz) must be greater than --from ({f_from:g} Hz)", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    return {"start": f_from, "stop": f_to, "n": 400 if n is None else n, "spacing": "log"}


@_command()
def frf(
    case: str = typer.Argument(..., help="YAML case file or built-in case name with harvesters"),
    f_from: Optional[float] = typer.Option(
        None, "--from", help="first frequency (Hz); default: half the first short-circuit frequency"
    ),
    f_to: Optional[float] = typer.Option(
        None, "--to", help="last frequency (Hz); default: twice the first short-circuit frequency"
    ),
    n: Optional[int] = typer.Option(
        None, "--n", min=2, max=100000, help="number of frequencies, log-spaced (default 400)"
    ),
    resistances: Optional[str] = typer.Option(
        None,
        "--resistances",
        metavar="R1,R2,...",
        help="load resistances (ohm) replacing every harvester's resistor in turn (resistor circuits only)",
    ),
    input_kind: str = typer.Option(
        "base_acceleration", "--input", help="base_acceleration (per m/s^2) or tip_force (per N)"
    ),
    about: str = typer.Option(
        "static", "--about", help="linearize about the 'static' equilibrium or the 'undeformed' state"
    ),
    output: Optional[Path] = typer.Option(
        None, "-o", "--output", help="netCDF file for the frequency-response dataset"
    ),
    plot_dir: Optional[Path] = typer.Option(
        None, "--plot", help="folder for frf_voltage.png, frf_power.png and, with resistances, frf_optimum.png"
    ),
):
    """Linear frequency response of a case's harvesters (the case's analysis section is replaced).

    Per unit base acceleration along the case's base-excitation direction (z without one), or per
    newton of tip force along z: port voltage, current and time-averaged power, and the tip
    displacement relative to the root. With --resistances every harvester port's resistor takes
    each value in turn, and the resistance of the largest total power is found at each
    frequency. Without --from/--to/--n a case whose analysis is a frequency response keeps its
    frequencies. Prints the peak frequency, the peak total power per g^2 (g = 9.80665 m/s^2) and
    the optimum resistance at the peak.
    """
    from . import api
    from .case import CaseError, case_from_dict
    from .output import check_output_dir
    from .solvers.common import SolverError

    c = _load(case)
    if not c.harvesters:
        typer.echo(f"error: case {case!r} has no harvesters: a frequency response needs at least one", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    if input_kind not in ("base_acceleration", "tip_force") or about not in ("static", "undeformed"):
        typer.echo("error: --input must be base_acceleration|tip_force and --about static|undeformed", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    res = _parse_resistances(resistances) if resistances is not None else None
    if res is not None:
        bad = [f"circuits[{i}] ({ci.kind})" for i, ci in enumerate(c.circuits) if ci.kind != "resistor"]
        if bad or not c.circuits:
            typer.echo(
                f"error: --resistances (analysis.resistances_ohm): replaces the resistors of resistor circuits, "
                f"but {', '.join(bad) + ' is not a resistor' if bad else 'the case has no circuits'}",
                err=True,
            )
            raise typer.Exit(EXIT_BAD_INPUT)
    if output is not None:
        output = _check_output(output, case)
    if plot_dir is not None:
        check_output_dir(plot_dir, what="--plot")
    if res is None and c.analysis.kind == "frequency_response":
        res = c.analysis.resistances_ohm
    be = c.loads.base_excitation
    direction = list(be.direction) if (input_kind == "base_acceleration" and be is not None) else [0.0, 0.0, 1.0]
    try:
        freqs = _frf_range(c, f_from, f_to, n)
        if not isinstance(freqs, (list, dict)):
            freqs = freqs.model_dump()
        an = {
            "kind": "frequency_response",
            "frequency_hz": freqs,
            "resistances_ohm": res,
            "about": about,
            "input": {"kind": input_kind, "direction": direction},
        }
        c2 = case_from_dict({**c.model_dump(mode="json"), "analysis": an})
        ds = api.run(c2)
    except CaseError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    except SolverError as err:
        typer.echo(f"error: the static equilibrium to linearize about failed: {err} (try --about undeformed)", err=True)
        raise typer.Exit(EXIT_FAILED)
    from .frf import summary_line

    typer.echo(
        f"{c.name}: frequency response, {ds.sizes['frequency']} frequencies "
        f"{float(ds['frequency'][0]):.5g} to {float(ds['frequency'][-1]):.5g} Hz"
        + (f", {ds.sizes['resistance']} resistances" if "resistance" in ds.dims else "")
    )
    typer.echo(summary_line(ds).strip())
    if output is not None:
        _save(ds, output)
        typer.echo(f"frequency response -> {output}")
    if plot_dir is not None:
        from .plots import plot_frf_figures

        for p in plot_frf_figures(ds, plot_dir):
            typer.echo(f"plot -> {p}")


@_command()
def linearize(
    case: str = typer.Argument(..., help="YAML case file or built-in case name"),
    output: Path = typer.Option(..., "-o", "--output", help="the model file: .nc (netCDF) or .mat (MATLAB)"),
    inputs: Optional[str] = typer.Option(
        None,
        "--inputs",
        metavar="NAME,...",
        help="inputs, e.g. voltage:PORT,base_acceleration_z,gust_velocity,tip_force_z",
    ),
    outputs: Optional[str] = typer.Option(
        None,
        "--outputs",
        metavar="NAME,...",
        help="outputs, e.g. tip_displacement_z,tip_velocity_z,voltage:PORT,current:PORT,root_bending_moment",
    ),
    about: str = typer.Option(
        "static", "--about", help="linearize about the 'static' equilibrium or the 'undeformed' state"
    ),
):
    """Linear state-space model x' = A x + B u, y = C x + D u of a case, for control design.

    The case is linearized about its static (aeroelastic) equilibrium or the undeformed state;
    the states are physical (strains, strain rates, port voltages, currents, inflow states).
    An input voltage:PORT drives that port by an ideal voltage source (an actuator: its own
    circuit no longer sets its voltage). Without --inputs/--outputs the defaults of
    piezowing.linearize are used. Bad names exit 2 naming the field and the valid choices.
    Prints the size, the slowest eigenvalues and where the model went. See docs/linear_models.md.
    """
    from .case import CaseError
    from .linear import linearize as _linearize
    from .output import check_output_file
    from .solvers.common import SolverError

    c = _load(case)
    output = check_output_file(output, suffixes=(".nc", ".mat"), inputs=[case], what="-o/--output")
    if about not in ("static", "undeformed"):
        typer.echo(f"error: --about: must be 'static' or 'undeformed', got {about!r}", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)

    def names(text):
        return None if text is None else [s.strip() for s in text.split(",") if s.strip()]

    try:
        lm = _linearize(c, inputs=names(inputs), outputs=names(outputs), about=about)
    except CaseError as err:
        typer.echo(
            f"error: {str(err).replace('inputs:', '--inputs:', 1).replace('outputs:', '--outputs:', 1)}", err=True
        )
        raise typer.Exit(EXIT_BAD_INPUT)
    except SolverError as err:
        typer.echo(f"error: the static equilibrium to linearize about failed: {err} (try --about undeformed)", err=True)
        raise typer.Exit(EXIT_FAILED)
    import numpy as np

    lam = lm.eigenvalues()
    slow = lam[np.argsort(np.abs(lam))]
    slow = slow[slow.imag >= 0][:3]
    typer.echo(
        f"{c.name}: linear model about the {about} state, {lm.n_states} states, {len(lm.input_names)} inputs "
        f"({', '.join(lm.input_names)}), {len(lm.output_names)} outputs ({', '.join(lm.output_names)})"
    )
    typer.echo(
        "  slowest eigenvalues (1/s): "
        + ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in slow)
        + f"; largest real part {lam[0].real:.4g} 1/s"
    )
    try:
        lm.save(output)
    except OSError as err:
        typer.echo(
            f"error: cannot write {output}: {err.strerror or err}; any previous file of that name is "
            "unchanged and no partial file was left",
            err=True,
        )
        raise typer.Exit(EXIT_FAILED)
    typer.echo(f"linear model -> {output}")


# ------------------------------------------------------------------------------------------
# post-processing
# ------------------------------------------------------------------------------------------
@_command()
def plot(
    result: Path = typer.Argument(..., help="netCDF result file written by 'piezowing run' or 'piezowing flutter'"),
    out_dir: Path = typer.Option(Path("plots"), "-o", "--out-dir", help="folder for the PNG files (created)"),
    t_from: Optional[float] = typer.Option(None, "--from", help="start of the RMS window and of the 3-D snapshots (s)"),
    t_to: Optional[float] = typer.Option(None, "--to", help="end of the RMS window (s)"),
):
    """Write the PNG figures that suit a result and print their paths, one per line.

    static: deformed shape (3-D) and element strains; modal: mode shapes; dynamic: tip
    history, port voltages and their sum, RMS voltage per port, 3-D snapshots of the wing;
    flutter: damping ratio and frequency against speed; flutter map: flutter speed against the
    parameter and the growth-rate map over parameter and speed.
    """
    from .output import check_output_dir
    from .plots import plot_result

    ds = _load_result(result)
    check_output_dir(out_dir, what="-o/--out-dir")
    try:
        paths = plot_result(ds, out_dir, t_start_s=t_from, t_end_s=t_to)
    except (ValueError, KeyError) as err:
        typer.echo(f"error: cannot plot {str(result)!r}: {err}", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    for p in paths:
        typer.echo(str(p))


@_command()
def vtk(
    result: Path = typer.Argument(..., help="netCDF result file written by 'piezowing run'"),
    out_dir: Path = typer.Option(
        Path("vtk"), "-o", "--out-dir", help="folder for the .vtp files and the .pvd (created)"
    ),
    every: int = typer.Option(
        1, "--every", min=1, help="write every n-th stored time step (the last is always written)"
    ),
):
    """Write the deformed reference line for ParaView: one .vtp (VTK XML PolyData) per time step
    and a .pvd collection with the time values; prints the .pvd path.

    Point data: displacement (from the unstressed shape), velocity, arc_length; cell data (one
    3-node polyline per element): eps_x, kappa_x, kappa_y, kappa_z and the 4-component strain.
    Open the .pvd in ParaView. A modal result gives one file per mode (point data mode_shape).
    """
    from .output import check_output_dir
    from .vtk import write_vtk_series

    ds = _load_result(result)
    check_output_dir(out_dir, what="-o/--out-dir")
    if "node_position" not in ds and "mode_shape" not in ds:
        typer.echo(f"error: {str(result)!r} holds no node positions or mode shapes (not a run result)", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    try:
        pvd = write_vtk_series(ds, out_dir, every=every)
    except (ValueError, KeyError) as err:
        typer.echo(f"error: cannot write VTK files for {str(result)!r}: {err}", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    n = len(list(pvd.parent.glob(f"{pvd.stem}_*.vtp")))
    typer.echo(f"{pvd}\t({n} .vtp files)")


@_command()
def rms(
    result: Path = typer.Argument(..., help="netCDF result file of a dynamic run"),
    var: str = typer.Option(
        "voltage", "--var", help="time-series variable with a 'port' (or any) dimension: voltage, current, power, ..."
    ),
    t_from: Optional[float] = typer.Option(None, "--from", help="window start (s); default: first output"),
    t_to: Optional[float] = typer.Option(None, "--to", help="window end (s); default: last output"),
):
    """Print the RMS of a time series of a dynamic result over [--from, --to], one line per port
    (name, tab, value in the variable's units); the last line is the RMS of the sum over ports.

    --var power is the RMS of the instantaneous power v i, not the mean harvested power:
    'piezowing power RESULT' prints that (a note on stderr says so).
    """
    from .results import rms as _rms

    ds = _load_result(result)
    if var not in ds:
        names = [k for k, v in ds.data_vars.items() if "time" in v.dims]
        typer.echo(
            f"error: --var {var!r} is not in the result; time series there: {', '.join(names) or 'none'}", err=True
        )
        raise typer.Exit(EXIT_BAD_INPUT)
    if "time" not in ds[var].dims:
        typer.echo(f"error: --var {var!r} has no time dimension (is this a dynamic result?)", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    if t_from is not None and t_to is not None and t_to <= t_from:
        typer.echo(f"error: --to ({t_to}) must be greater than --from ({t_from})", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    try:
        r = _rms(ds, var, t_from, t_to)
    except ValueError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    units = r.attrs.get("units", "")
    if var == "power":
        typer.echo(
            "note: this is the RMS of the instantaneous power v i, not the mean harvested power that papers "
            "report: 'piezowing power RESULT' prints that",
            err=True,
        )
    if r.ndim == 0:
        typer.echo(f"{var}\t{float(r):.6g} {units}".rstrip())
        return
    if r.ndim > 1:
        # e.g. strain (element, component): one line per entry, labelled by every index
        flat = r.stack(entry=r.dims)
        for idx, val in zip(flat["entry"].values, flat.values):
            lab = " ".join(f"{d}={i}" for d, i in zip(r.dims, idx))
            typer.echo(f"{lab}\t{val:.6g} {units}".rstrip())
        return
    dim = r.dims[0]
    for lab, val in zip(r[dim].values, r.values):
        typer.echo(f"{lab}\t{val:.6g} {units}".rstrip())
    if dim == "port" and r.size > 1:
        tot = ds[var].sum("port").to_dataset(name="total")
        tot["total"].attrs["units"] = units
        typer.echo(f"sum\t{float(_rms(tot, 'total', t_from, t_to)):.6g} {units}".rstrip())


@_command()
def power(
    result: Path = typer.Argument(..., help="netCDF result file of a dynamic run"),
    t_from: Optional[float] = typer.Option(None, "--from", help="window start (s); default: first output"),
    t_to: Optional[float] = typer.Option(None, "--to", help="window end (s); default: last output"),
):
    """Print the mean harvested power over [--from, --to]: one line per port (name, tab, W), then
    the total over ports.

    The mean is the time average of v i (trapezoidal over the stored samples), the power
    delivered to each port's circuit; for a resistor R it is V_rms^2 / R. (rms --var power is
    the RMS of the instantaneous power, a different number.)
    """
    from .results import mean_power

    ds = _load_result(result)
    if "power" not in ds or "time" not in ds["power"].dims:
        typer.echo(f"error: {str(result)!r} has no 'power' time series (is this a dynamic result?)", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    if t_from is not None and t_to is not None and t_to <= t_from:
        typer.echo(f"error: --to ({t_to}) must be greater than --from ({t_from})", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    try:
        p = mean_power(ds, t_from, t_to)
    except ValueError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    for lab, val in zip(p["port"].values, p.values):
        typer.echo(f"{lab}\t{val:.6g} W")
    typer.echo(f"total\t{float(p.sum('port')):.6g} W")


# ------------------------------------------------------------------------------------------
# studies
# ------------------------------------------------------------------------------------------
def _parse_speeds(text: str):
    import numpy as np

    parts = text.split(":")
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        vals = None
    if vals is None or len(vals) != 3:
        typer.echo(f"error: --speeds {text!r}: expected START:STOP:STEP in m/s, e.g. 20:80:5", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    a, b, h = vals
    if not all(np.isfinite(vals)) or h <= 0 or b <= a or a < 0:
        typer.echo(f"error: --speeds {text!r}: need 0 <= START < STOP and STEP > 0", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    n = int(np.floor((b - a) / h + 1e-9)) + 1
    if n < 2 or n > 10000:
        typer.echo(f"error: --speeds {text!r} gives {n} speeds; need 2 to 10000", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    return a + h * np.arange(n)


@_command()
def flutter(
    case: str = typer.Argument(..., help="YAML case file or built-in case name with an aerodynamics section"),
    speeds: str = typer.Option(
        ..., "--speeds", help="speed sweep START:STOP:STEP in m/s (STOP included), e.g. 20:80:5"
    ),
    output: Optional[Path] = typer.Option(
        None, "-o", "--output", help="netCDF file for the flutter dataset (eigenvalues, damping, frequency per speed)"
    ),
    plot_dir: Optional[Path] = typer.Option(
        None, "--plot", help="folder for flutter.png (damping ratio and frequency against speed)"
    ),
    tol: float = typer.Option(
        0.01,
        "--tol",
        min=1e-9,
        help="tolerance on the refined flutter and divergence speeds (m/s; at most 0.1 % of the speed is used)",
    ),
    zeta_tol: float = typer.Option(
        1e-4,
        "--zeta-tol",
        min=0.0,
        max=0.1,
        help="near-neutral threshold: a root is unstable only when its damping ratio is below -zeta_tol",
    ),
):
    """Find the flutter speed of a case by an eigenvalue sweep over the freestream speed.

    At every speed the static aeroelastic equilibrium is solved and the coupled system
    (structure, inflow states, circuits as in the case) is linearized about it; flutter is where
    an oscillatory root first crosses into the right half plane, divergence where a
    non-oscillatory root does (both refined by Brent's method between the bracketing speeds, to
    --tol or 0.1 % of the speed, whichever is tighter). The same sweep as a case analysis:
    'analysis: {kind: flutter, speeds_m_s: ...}' with 'piezowing run'.
    Prints the flutter speed and frequency (or that none was found in the range) and any
    divergence speed, with a warning when the divergence comes before the flutter speed. Each
    speed's equilibrium starts from the previous one; a speed whose static solve fails is
    recorded (one warning line names them) and the sweep goes on. A root is unstable only when
    its damping ratio is below -zeta_tol. The case's analysis section is ignored.
    """
    from .interrupts import stop_requests
    from .output import check_output_dir
    from .solvers.common import SolverError
    from .studies.aeroelastic import flutter_dataset, flutter_search

    c = _load(case)
    if c.aerodynamics is None:
        typer.echo(
            f"error: case {case!r} has no aerodynamics section (aerodynamics: speed_m_s, chord_m, ...)", err=True
        )
        raise typer.Exit(EXIT_BAD_INPUT)
    U = _parse_speeds(speeds)
    if output is not None:
        output = _check_output(output, case)
    if plot_dir is not None:
        check_output_dir(plot_dir, what="--plot")
    with stop_requests(defer=False, latch=True) as stop:
        try:
            res = flutter_search(c, U, tol_m_s=tol, zeta_tol=zeta_tol)
        except SolverError as err:
            typer.echo(f"error: equilibrium solve failed at every speed of the sweep: {err}", err=True)
            raise typer.Exit(EXIT_FAILED)
        except ValueError as err:
            typer.echo(f"error: {err}", err=True)
            raise typer.Exit(EXIT_BAD_INPUT)
        stop.defer = True
        ds = flutter_dataset(res)
        ds.attrs.update({"analysis": "flutter", "case_name": c.name})
        done = res.speeds_m_s
        bad = res.failed_speeds_m_s
        if bad:
            typer.echo(_failed_line(bad), err=True)
        if res.flutter_speed_m_s is not None:
            typer.echo(f"flutter speed: {res.flutter_speed_m_s:.4f} m/s")
            typer.echo(f"flutter frequency: {res.flutter_frequency_hz:.4f} Hz")
        else:
            typer.echo(
                f"no flutter between {done[0]:g} and {done[-1]:g} m/s (largest growth rate at {done[-1]:g} "
                f"m/s: {res.max_real[-1]:.4g} 1/s)"
            )
        if res.divergence_speed_m_s is not None:
            if res.divergence_refined:
                typer.echo(f"divergence speed: {res.divergence_speed_m_s:.4f} m/s")
            else:
                typer.echo(f"divergence at or below: {res.divergence_speed_m_s:.4f} m/s")
            if res.flutter_speed_m_s is not None and res.divergence_speed_m_s < res.flutter_speed_m_s:
                typer.echo(
                    f"warning: flutter above divergence: the divergence at {res.divergence_speed_m_s:.4f} m/s "
                    "comes first",
                    err=True,
                )
        if output is not None:
            _save(ds, output)
            typer.echo(f"flutter dataset -> {output}" + ("" if res.complete else " (incomplete: attrs complete = 0)"))
        if plot_dir is not None:
            from .plots import plot_flutter, save_figure

            p = save_figure(plot_flutter(ds), Path(plot_dir) / "flutter.png")
            typer.echo(f"plot -> {p}")
    if not res.complete:
        from .interrupts import exit_code

        typer.echo(f"warning: sweep incomplete ({res.status}); {done.size} of {U.size} speeds computed", err=True)
        raise typer.Exit(exit_code(res.signal) if res.signal else EXIT_FAILED)
    code = _late_signal(stop, output if output is not None else "the printed lines")
    if code:
        raise typer.Exit(code)


@_command()
def reproduce(
    study: Optional[str] = typer.Argument(None, help="one study name (see --list); default: all studies"),
    out_dir: Path = typer.Option(
        Path("reproduction"), "-o", "--out-dir", help="folder for the report (report.md), data and figures"
    ),
    fast: bool = typer.Option(
        False, "--fast", help="shorter runs and coarser sweeps: a quick check, not the published numbers"
    ),
    list_: bool = typer.Option(False, "--list", help="list the studies with their descriptions and exit"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress messages"),
):
    """Rerun the seed paper's reproduction studies and write a Markdown report (report.md).

    Calls piezowing.report.reproduce(out_dir, studies=[STUDY] or all, fast=--fast) and prints
    the report's path.
    """
    try:
        from . import report
    except ImportError as err:
        typer.echo(
            f"error: the reproduction module piezowing.report is not available in this installation ({err})", err=True
        )
        raise typer.Exit(EXIT_FAILED)
    studies = getattr(report, "STUDIES", {})
    if list_:
        for name, desc in studies.items():
            typer.echo(f"{name}\t{desc}")
        return
    if study is not None and studies and study not in studies:
        typer.echo(f"error: unknown study {study!r}; available: {', '.join(studies)}", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)

    # the studies write many files as they go: a signal raises (KeyboardInterrupt) and the
    # report says it is incomplete, instead of ending the process at once
    import signal

    from .interrupts import raise_on_termination

    signal.signal(signal.SIGINT, signal.default_int_handler)
    raise_on_termination()

    def progress(*args, **kwargs):
        if not quiet:
            typer.echo(" ".join(str(a) for a in args), err=True)

    from .solvers.common import SolverError

    try:
        path = report.reproduce(out_dir, studies=[study] if study else None, fast=fast, progress=progress)
    except SolverError as err:
        typer.echo(f"error: a study failed to solve: {err}", err=True)
        raise typer.Exit(EXIT_FAILED)
    except KeyboardInterrupt:
        typer.echo("error: interrupted by user; the report is incomplete", err=True)
        raise typer.Exit(EXIT_FAILED)
    except (KeyError, ValueError) as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    typer.echo(str(path))


@_command("compile")
def compile_kernels(
    force: bool = typer.Option(False, "--force", help="rebuild even if a module of this key exists"),
    check: bool = typer.Option(False, "--check", help="only say whether the module exists (exit 1 if not)"),
):
    """Compile the kernels ahead of time (once per installation; 1-2 min on 2 cores).

    Later processes load the compiled module (~0.1 s) instead of compiling the kernels on their
    first run (35-55 s with an empty Numba cache). The module is keyed by the kernels' sources
    and the Python, NumPy, Numba and CPU it is built for, and stored beside Numba's cache
    (PIEZOWING_AOT_DIR chooses another directory; PIEZOWING_AOT=0 turns it off). Needs a C
    compiler. Modules of other keys (older sources) are removed.
    """
    from . import aot, kernels

    path = aot.module_path()
    if check:
        typer.echo(f"{path}: {'present' if path.exists() else 'absent'}")
        raise typer.Exit(0 if path.exists() else EXIT_FAILED)
    typer.echo(f"compiling the kernels into {path} ...")
    try:
        path, secs = kernels.build(force=force)
    except Exception as err:  # noqa: BLE001 - a compiler or linker failure: the JIT still works
        typer.echo(
            f"error: ahead-of-time compile failed ({type(err).__name__}: {err}); "
            "the kernels will be compiled on first use instead",
            err=True,
        )
        raise typer.Exit(EXIT_FAILED)
    removed = aot.remove_stale()
    typer.echo(
        f"{'built in %.1f s' % secs if secs else 'already built'}"
        + (f"; removed {removed} stale module file(s)" if removed else "")
    )


@_command()
def schema(study: bool = typer.Option(False, "--study", help="the schema of the design-study file instead")):
    """Print the JSON Schema of the case file (or, with --study, of the design-study file)."""
    if study:
        from .design.study import study_schema

        typer.echo(json.dumps(study_schema(), indent=2))
        return
    from .case import Case

    typer.echo(json.dumps(Case.model_json_schema(), indent=2))


_WORKERS_HELP = (
    "worker processes of a dask LocalCluster (1 thread each, BLAS pinned to one thread); 1 runs "
    "serially in this process; default: the number of CPUs"
)
_SCHEDULER_HELP = "address of a running dask scheduler (e.g. tcp://10.0.0.1:8786) instead of a LocalCluster"


def _workers(workers: Optional[int]) -> int:
    import os

    return int(workers) if workers is not None else max(1, os.cpu_count() or 1)


@_command()
def sweep(
    study: Path = typer.Argument(..., help="design-study file (YAML; see docs/design_studies.md)"),
    output: Path = typer.Option(Path("sweep.nc"), "-o", "--output", help="netCDF file to write (.nc)"),
    workers: Optional[int] = typer.Option(None, "--workers", "-w", min=1, help=_WORKERS_HELP),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help=_SCHEDULER_HELP),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress lines"),
):
    """Run a study's design (full-factorial grid, Latin hypercube, Sobol or random; the study's
    'design' section) and write every metric of every point to one netCDF file.

    A grid has the parameters as dimensions; a space-filling design has a 'sample' dimension with
    the parameters as variables. A failed point is NaN with status 1 and its failure_reason. The
    study, its base case, paths and metrics are checked before any run (exit 2 naming the field).
    Ctrl-C or SIGTERM stops starting new points; the points done are written (attrs complete = 0).
    """
    from .design.study import load_study
    from .design.sweep import run_sweep
    from .interrupts import exit_code, stop_requests

    ps = load_study(study)
    output = _check_output(output, str(study))
    with stop_requests(defer=True, latch=True) as stop:
        ds = run_sweep(ps, workers=_workers(workers), scheduler=scheduler, quiet=quiet, stop=lambda: stop.requested)
        _save(ds, output)
    if not quiet:
        typer.echo(
            f"{output}: {ds.attrs['n_points']} points, {ds.attrs['n_failed']} failed, "
            f"{ds.attrs['wall_time_s']:.1f} s ({ds.attrs['mode']})"
        )
    if stop.requested:
        typer.echo(f"warning: stopped by {stop.signum}; the points done are in {output} (attrs complete = 0)", err=True)
        raise typer.Exit(exit_code(stop.signum))


@_command()
def optimize(
    study: Path = typer.Argument(..., help="design-study file (YAML; see docs/design_studies.md)"),
    trials: int = typer.Option(
        ..., "--trials", "-n", min=1, help="finished trials in all (a resumed study counts the trials it already has)"
    ),
    out_dir: Path = typer.Option(
        Path("optimize"), "-o", "--out-dir", help="folder for study.db, trials.nc and the best case(s) (created)"
    ),
    storage: Optional[str] = typer.Option(
        None, "--storage", help="Optuna storage URL (default: sqlite:///OUT_DIR/study.db)"
    ),
    resume: bool = typer.Option(False, "--resume", help="continue the study stored under the study's name"),
    workers: Optional[int] = typer.Option(None, "--workers", "-w", min=1, help=_WORKERS_HELP),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help=_SCHEDULER_HELP),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress lines"),
):
    """Optimize a study's objectives under its constraints with Optuna (TPE for one objective,
    NSGA-II for several, or the study's optimizer.sampler), trials stored in an SQLite database.

    Every finished trial is stored as it finishes, so a study stopped at any point continues with
    --resume (trials left running are marked failed). A failed trial is recorded as FAIL with its
    reason (user attribute failure_reason) and the study goes on. Writes OUT_DIR/trials.nc (every
    trial), OUT_DIR/best.yaml (one objective) or OUT_DIR/pareto/trial_NNNN.yaml (the Pareto set):
    runnable case files. Open the database with: optuna-dashboard sqlite:///OUT_DIR/study.db
    """
    from .design.optimize import run_optimize
    from .design.study import load_study
    from .interrupts import exit_code, stop_requests
    from .output import check_output_dir

    ps = load_study(study)
    check_output_dir(out_dir, what="-o/--out-dir")
    with stop_requests(defer=True, latch=True) as stop:
        res = run_optimize(
            ps,
            trials,
            out_dir,
            storage=storage,
            resume=resume,
            workers=_workers(workers),
            scheduler=scheduler,
            quiet=quiet,
            stop=lambda: stop.requested,
        )
    ds = res.dataset
    if not quiet:
        n_fail = int((ds["status"] == 1).sum())
        typer.echo(f"{out_dir}: {ds.sizes['trial']} trials ({res.n_new} new, {n_fail} failed; {res.mode})")
        for p in res.best_cases:
            typer.echo(str(p))
    if stop.requested:
        typer.echo(
            f"warning: stopped by signal {stop.signum}; finished trials are stored; continue with --resume", err=True
        )
        raise typer.Exit(exit_code(stop.signum))


@_command("study-plot")
def study_plot(
    result: Path = typer.Argument(..., help="netCDF file of 'piezowing sweep', or trials.nc of 'piezowing optimize'"),
    out_dir: Path = typer.Option(Path("study_plots"), "-o", "--out-dir", help="folder for the PNG files (created)"),
):
    """Plot a study result: parameter-vs-metric scatter (scatter.png), heat maps of every metric
    for a grid over two parameters (heatmap_METRIC.png) and, for two or more objectives, the
    Pareto front (pareto.png); prints the paths written."""
    from .design.plots import plot_study
    from .output import check_output_dir

    ds = _load_result(result)
    check_output_dir(out_dir, what="-o/--out-dir")
    try:
        paths = plot_study(ds, out_dir)
    except (ValueError, KeyError) as err:
        typer.echo(f"error: cannot plot {str(result)!r}: {err}", err=True)
        raise typer.Exit(EXIT_BAD_INPUT)
    for p in paths:
        typer.echo(str(p))


def main():  # pragma: no cover - the console script (piezowing._entry)
    """Run the app; the console entry's signal handling stays in place (see piezowing._entry)."""
    sys.exit(app())


if __name__ == "__main__":  # pragma: no cover
    main()
