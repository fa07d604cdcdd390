"""Time-domain driver: runs the compiled generalized-alpha loop in chunks with progress.

The loop stops cleanly on Newton failure, non-finite states or a stop request (Ctrl-C, and
SIGTERM/SIGHUP under the command-line interface; :mod:`piezowing.interrupts`): what was computed
is kept and flagged (``DynamicResult.status``), down to the last accepted step even when it falls
between two output samples.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..interrupts import SIGINT, stop_requests
from ..kernels import march, march_adaptive, mass_columns, nodal_states, powers, residual, tangent_fd_into
from ..model.parameters import SystemArrays
from ..piezo.circuits import PORT_PRESCRIBED, TAU_PRESCRIBED_S
from ..piezo.network import EL_SWITCH, SWITCH_LOG_ROWS
from ..system import step_mass_rows
from .common import SolverError, block_scales, rate_atol, single_thread_blas
from .genalpha import (
    N_ENERGY_COLUMNS,
    AdaptiveSettings,
    GeneralizedAlpha,
    MarchSettings,
    MarchState,
    Output,
    StepControl,
    StoredTangent,
    Tolerances,
    energy_columns_into,
    with_switch_states_py,
)
from .settings import NewtonSettings

STATUS_TEXT = {
    0: "complete",
    1: "Newton iteration failed to converge",
    2: "state became non-finite",
    3: "interrupted by user",
}


@dataclass(frozen=True)
class SteadyState:
    """Stop a fixed-step run at a periodic steady state (see :class:`~piezowing.case.SteadyStateOptions`).

    After each cycle of ``period_s`` (from ``t0``) the cycle's measures are compared with the
    previous cycle's: the tip-displacement amplitude (half the peak-to-peak range, largest
    component, relative to the root) and the RMS of each port voltage. The run stops after the
    first cycle ``k >= min_cycles`` where, in this cycle and the one before, every measure's change
    ``d_k`` (relative to the measure), extrapolated to the changes still to come ``d_k / (1 - r)``
    with ``r = d_k / d_{k-1}`` (clipped to [0, 0.99]), is below ``tolerance``.
    """

    period_s: float
    tolerance: float = 1e-3
    min_cycles: int = 3

    def __post_init__(self):
        if not (np.isfinite(self.period_s) and self.period_s > 0):
            raise ValueError(f"steady state: period_s must be finite and > 0, got {self.period_s!r}")
        if not 0 < self.tolerance < 1:
            raise ValueError(f"steady state: tolerance must lie in (0, 1), got {self.tolerance!r}")
        if self.min_cycles < 2:
            raise ValueError(f"steady state: min_cycles must be >= 2, got {self.min_cycles!r}")


@dataclass
class SteadyStateOutcome:
    """What the steady-state check found."""

    settled: bool
    settling_time_s: float  # end of the cycle at which the run settled (NaN if it did not)
    cycles: int  # complete cycles run
    period_s: float
    tolerance: float
    tip_amplitude_m: np.ndarray  # (cycles,) per-cycle tip-displacement amplitude
    voltage_rms_V: np.ndarray  # (cycles, n_port) per-cycle RMS port voltage
    change: np.ndarray  # (cycles,) the extrapolated relative change of each cycle (NaN for the first)


@dataclass
class DynamicResult:
    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    energy: np.ndarray  # columns: kinetic, strain, electric, W_ext, W_damp, W_load, W_source
    status: int
    message: str
    wall_s: float
    steps: int
    tangent_refreshes: int  # fixed step: tangent refreshes; error-controlled step: rejected steps
    newton_iterations: int
    signal: int = 0  # the signal that stopped the run (status 3), 0 otherwise
    steady: SteadyStateOutcome | None = None  # the steady-state check's findings, when one was asked for
    # the circuit networks' switching events (rows: time s, element, new state 1 closed / 0 open;
    # piezowing.piezo.network, "Switch"), the first SWITCH_LOG_ROWS of the run
    switch_events: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    @property
    def complete(self) -> bool:
        return self.status == 0


def _snapshot(state, tangent, out, i_out, done, n_ref, n_it, n_steps) -> dict:
    """The whole state of a fixed-step run after a chunk (see :func:`simulate`'s ``checkpoint``)."""
    snap = {f"state.{k}": np.array(v) for k, v in state._asdict().items()}
    snap.update({f"tangent.{k}": np.array(v) for k, v in tangent._asdict().items()})
    snap.update({f"out.{k}": np.array(v[:i_out]) for k, v in out._asdict().items()})
    snap["counters"] = np.array([i_out, done, n_ref, n_it, n_steps], dtype=np.int64)
    return snap


def _restore(snap: dict, state, tangent, out, n_steps: int):
    """Fill the run's arrays from a snapshot of :func:`_snapshot`; returns (i_out, done, n_ref, n_it)."""
    i_out, done, n_ref, n_it, n_total = (int(c) for c in snap["counters"])
    if n_total != n_steps:
        raise ValueError(f"the checkpoint is of a run of {n_total} steps, this one has {n_steps}")
    for prefix, group in (("state", state), ("tangent", tangent), ("out", out)):
        for k, arr in group._asdict().items():
            saved = snap.get(f"{prefix}.{k}")
            dest = arr[: saved.shape[0]] if prefix == "out" and saved is not None else arr
            if saved is None or saved.shape != dest.shape or saved.dtype != dest.dtype:
                raise ValueError(f"the checkpoint does not match the model ({prefix}.{k})")
            dest[...] = saved
    return i_out, done, n_ref, n_it


def resample(res: DynamicResult, interval_s: float) -> DynamicResult:
    """The stored states of an error-controlled run on the regular grid ``t0 + k interval_s``
    (and its last time), interpolated between the accepted steps around each sample: the
    coordinates by cubic Hermite interpolation in ``X`` with the rates ``V`` as its slopes, the
    rates likewise with the accelerations, the accelerations and the energy columns linearly
    (the balance, linear in the columns, then holds at the samples as at the steps: the
    interpolation of the steps' residuals). The interpolation's error is O(h^4) in ``X`` and
    ``V`` for the steps' size ``h``, below the O(h^2) of the steps themselves."""
    if not interval_s > 0:
        raise ValueError(f"resample: the interval must be positive, got {interval_s!r}")
    t = res.t
    if t.size < 2:
        return res
    n_reg = int(np.floor((t[-1] - t[0]) / interval_s * (1 + 1e-12))) + 1
    ts = t[0] + interval_s * np.arange(n_reg)
    if t[-1] - ts[-1] > 1e-9 * interval_s:
        ts = np.append(ts, t[-1])  # the last accepted step (the end, or where the run stopped)
    ts[-1] = min(ts[-1], t[-1])
    j = np.clip(np.searchsorted(t, ts, side="right") - 1, 0, t.size - 2)
    h = (t[j + 1] - t[j])[:, None]
    s_ = ((ts - t[j]) / h[:, 0])[:, None]
    h00 = 2 * s_**3 - 3 * s_**2 + 1
    h10 = s_**3 - 2 * s_**2 + s_
    h01 = -2 * s_**3 + 3 * s_**2
    h11 = s_**3 - s_**2

    def hermite(y, dy):
        return h00 * y[j] + h10 * h * dy[j] + h01 * y[j + 1] + h11 * h * dy[j + 1]

    def linear(y):
        return (1 - s_) * y[j] + s_ * y[j + 1]

    return DynamicResult(
        ts,
        hermite(res.x, res.v),
        hermite(res.v, res.a),
        linear(res.a),
        linear(res.energy),
        res.status,
        res.message,
        res.wall_s,
        res.steps,
        res.tangent_refreshes,
        res.newton_iterations,
        res.signal,
        res.steady,
    )


def consistent_acceleration(sa: SystemArrays, x0, v0, t0=0.0) -> np.ndarray:
    """Solve r(x0, v0, a0) = 0 for a0 (rows without inertia, e.g. prescribed ports, give a0 = 0;
    with a circuit network, the least-squares a0 of smallest norm)."""
    n = sa.layout.n
    a0 = np.zeros(n)
    r0 = residual(x0, v0, a0, t0, 1.0, sa)
    Ma = mass_columns(np.asarray(x0, float), np.asarray(v0, float), t0, sa)
    for i in range(n):
        if not np.any(Ma[i] != 0.0):
            Ma[i, i] = 1.0
            r0[i] = 0.0
    if sa.circuit.el_kind.shape[0] == 0:
        return np.linalg.solve(Ma, -r0)
    # a circuit network's mass block may be singular without a row of zeros (a capacitor between
    # two nodes fixes the rate of their difference only): the smallest consistent accelerations
    return np.linalg.lstsq(Ma, -r0, rcond=None)[0]


def _newton_arrays(sa: SystemArrays, newton: NewtonSettings):
    """Absolute rate tolerances, coordinate scales and state-block boundaries for the Newton loop."""
    atol = rate_atol(sa, newton.atol_strain_rate, newton.atol_voltage_V, newton.atol_current_A, newton.atol_inflow_m_s)
    return atol, block_scales(sa), sa.layout.block_starts()


def _initial_state(sa: SystemArrays, x0, v0, t0_s: float):
    """Copies of the initial coordinates and rates, prescribed port voltages set to what their
    rows prescribe at the initial state: the signal plus any rate feedback at the initial strain
    rates. The row ``(C_p / tau) (v_p - u)`` is linear in ``v_p`` and ``u`` does not depend on
    it, so one residual gives ``v_p = v_p - r_p tau / C_p``."""
    lay = sa.layout
    x = lay.check("x0", x0)
    v = lay.check("v0", v0)
    c = sa.circuit
    pres = [p for p in range(lay.n_port) if c.port_kind[p] == PORT_PRESCRIBED]
    if pres:
        r = residual(x, v, np.zeros_like(v), float(t0_s), 1.0, sa)
        for p in pres:
            v[lay.port_start + p] -= r[lay.port_start + p] * TAU_PRESCRIBED_S / float(c.port_Cp[p])
    return x, v


def _switch_state(sa: SystemArrays) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A run's own switch states (from the model's initial states, which it does not change), its
    event log (rows time, element, new state) and event count (``MarchState.sw``, ``sw_log``,
    ``sw_count``); a model without switches: an empty log."""
    rows = SWITCH_LOG_ROWS if np.any(sa.circuit.el_kind == EL_SWITCH) else 0
    return sa.circuit.sw_state.copy(), np.zeros((rows, 3)), np.zeros(1, dtype=np.int64)


def simulate(
    sa: SystemArrays,
    x0: np.ndarray,
    v0: np.ndarray,
    t_end_s: float,
    integrator: GeneralizedAlpha,
    newton: NewtonSettings = NewtonSettings(),
    output_every: int = 1,
    t0_s: float = 0.0,
    progress=None,
    chunk_steps: int = 2000,
    step_control: StepControl | None = None,
    energy: bool = True,
    steady_state: SteadyState | None = None,
    checkpoint=None,
    checkpoint_every_s: float = 10.0,
    resume: dict | None = None,
) -> DynamicResult:
    """Integrate from (x0, v0) at t0 to t_end. ``progress(t, steps_per_s, done, total)`` is called per chunk.

    ``checkpoint(snapshot)`` (fixed step, no steady-state check) is called after a chunk at most
    every ``checkpoint_every_s`` seconds of wall time with the whole state of the run (a dict of
    arrays: the loop's state and stored tangent, the rows stored so far, the counters); a run
    given such a snapshot as ``resume`` goes on from it and ends with the result the uninterrupted
    run has (the same chunks, the same arithmetic).

    ``energy=False`` (fixed step only) skips the energy accounting: ``energy`` is then all NaN,
    and each step saves the evaluation of the energy terms (about 13 us of ~35 us per step at small
    steps on the seed wing); for runs that need the motion only.

    With ``step_control`` the step is error-controlled (``integrator.dt_s`` is the first step) and
    every accepted step is stored; otherwise the step is fixed and every ``output_every``-th is stored.

    The fixed-step run takes ``n = round((t_end_s - t0_s) / dt)`` steps and its times are
    ``t0_s + k dt`` (computed, not accumulated): the last one is ``t_end_s`` within round-off when
    the span is a whole number of steps. With ``steady_state`` (:class:`SteadyState`, fixed step
    only) the run stops at the end of the first settled cycle; ``t_end_s`` is the longest it runs,
    and ``DynamicResult.steady`` says what the check found.
    """
    if step_control is not None and steady_state is not None:
        raise ValueError("the steady-state check needs a fixed step (no step_control)")
    if (checkpoint is not None or resume is not None) and (step_control is not None or steady_state is not None):
        raise ValueError("checkpoints and resuming need a fixed step without a steady-state check")
    if step_control is not None:
        if np.any(sa.circuit.el_kind == EL_SWITCH):
            raise ValueError(
                "a circuit network with switches needs a fixed step (no step_control): the fixed-step "
                "loop locates the switching instants within its steps"
            )
        if not energy:
            raise ValueError("energy=False is available for fixed steps only")
        return _simulate_adaptive(sa, x0, v0, t_end_s, integrator, newton, step_control, t0_s, progress)
    ns = sa.layout.n_strain
    n = sa.layout.n
    if not t_end_s > t0_s:
        raise ValueError(f"t_end_s ({t_end_s}) must exceed the start time ({t0_s})")
    if output_every < 1:
        raise ValueError("output_every must be >= 1")
    h = integrator.dt_s
    n_steps = int(round((t_end_s - t0_s) / h))
    if n_steps < 1:
        raise ValueError("the time span is shorter than one step")
    am, af, beta, gamma = integrator.coefficients
    x, v = _initial_state(sa, x0, v0, t0_s)
    wall0 = time.perf_counter()
    with single_thread_blas(), stop_requests() as stop:
        a = consistent_acceleration(sa, x, v, t0_s)
        at = a.copy()
        # one row more than the regular samples: the last accepted step when it is not one of them
        n_out = n_steps // output_every + 2
        out_t = np.zeros(n_out)
        out_x = np.zeros((n_out, n))
        out_v = np.zeros((n_out, n))
        out_a = np.zeros((n_out, n))
        out_e = np.zeros((n_out, N_ENERGY_COLUMNS))
        T, U, Eel = powers(x, v, a, t0_s, sa)[:3] if energy else (0.0,) * 3
        out_t[0] = t0_s
        out_x[0], out_v[0], out_a[0] = x, v, a
        out_e[0, :3] = (T, U, Eel)
        W = np.zeros(6)
        wbuf = np.full(7 * n, np.nan)  # the loop evaluates the work forces at its start
        atol, xs, blocks = _newton_arrays(sa, newton)
        S = np.zeros((n, n))
        Di = np.zeros((n - ns, n - ns))
        BDi = np.zeros((ns, n - ns))
        DiC = np.zeros((n - ns, ns))
        Zref = np.zeros((ns, ns))
        Mref = np.zeros((step_mass_rows(sa), ns))  # the analytic columns at the stored tangent
        flags = np.zeros(1, dtype=np.int64)
        # the extrapolated predictor's previous accelerations; the error-feedback predictor's last
        # predictor error (none before the first step)
        a_hist = np.zeros(n) if newton.predictor == "error_feedback" else a.copy()
        settings = MarchSettings(
            float(h),
            int(output_every),
            am,
            af,
            beta,
            gamma,
            float(newton.rtol),
            int(newton.max_iter),
            float(newton.contraction),
            float(newton.kappa),
            int(newton.refresh_after),
            int(newton.mass_update_after),
            int(newton.predictor_code),
            float(newton.predictor_feedback),
            float(newton.refresh_blend),
            bool(energy),
        )
        sw, sw_log, sw_count = _switch_state(sa)
        state = MarchState(x, v, a, at, a_hist, W, wbuf, sw, sw_log, sw_count)
        tangent = StoredTangent(S, Di, BDi, DiC, Zref, Mref, flags)
        tol = Tolerances(atol, xs, blocks)
        out = Output(out_t, out_x, out_v, out_a, out_e)
        i_out = 1
        t = t0_s
        done = 0
        status = 0
        n_ref = 0
        n_it = 0
        first = True
        check = None
        if steady_state is not None:
            check = _SteadyCheck(steady_state, sa, t0_s, h, output_every)
            # chunks of whole cycles (rounded up to whole output samples): the check runs per chunk
            chunk_steps = check.steps_per_cycle
        if resume is not None:
            i_out, done, n_ref, n_it = _restore(resume, state, tangent, out, n_steps)
            first = False
            t = t0_s + done * h
        last_checkpoint = time.perf_counter()
        try:
            chunk = (
                max(1, -(-chunk_steps // output_every)) * output_every
                if check
                else max(1, chunk_steps // output_every) * output_every
            )
            while done < n_steps:
                m = min(chunk, n_steps - done)
                t = t0_s + done * h  # computed, not accumulated over the chunks
                # the first chunk builds the tangent; the loop decides later refreshes itself
                if first:
                    bp = beta * (1 - af) / (1 - am)
                    gp = gamma * (1 - af) / (1 - am)
                    tangent_fd_into(S, n, x, v, a, t, 1.0, bp * h * h, gp * h, 1.0, xs, sa, False)
                    if not np.all(np.isfinite(S)) or np.linalg.slogdet(S)[0] == 0.0:
                        raise SolverError("the tangent at the initial state is singular (check supports and circuits)")
                    first = False
                # keep the output cadence aligned with global step numbers
                status, k, t, i_out, nr, ni = march(settings, state, t, m, tangent, tol, out, i_out, sa)
                done += k
                n_ref += nr
                n_it += ni
                if progress is not None:
                    el = time.perf_counter() - wall0
                    progress(t, done / el if el > 0 else 0.0, done, n_steps)
                t = t0_s + done * h
                if status != 0:
                    break
                if check is not None and check.update(out_t[:i_out], out_x[:i_out], out_v[:i_out]):
                    break
                if stop.requested and done < n_steps:  # (a request in the last chunk: complete)
                    status = 3
                    if checkpoint is not None:  # where a resumed run goes on from
                        checkpoint(_snapshot(state, tangent, out, i_out, done, n_ref, n_it, n_steps))
                    break
                if checkpoint is not None and done < n_steps:
                    now = time.perf_counter()
                    if now - last_checkpoint >= checkpoint_every_s:
                        checkpoint(_snapshot(state, tangent, out, i_out, done, n_ref, n_it, n_steps))
                        last_checkpoint = now
        except KeyboardInterrupt:  # a handler of the caller's raised: the chunk's rows are kept
            status = 3
            filled = np.nonzero(out_t[1:] > out_t[0])[0]
            if filled.size:
                i_out = max(i_out, int(filled[-1]) + 2)
        if status != 2 and t > out_t[i_out - 1] + 0.5 * h and i_out < n_out:
            # the last accepted step between two samples (a stop, or a span that is not a
            # multiple of output_every); a non-finite state (status 2) is not stored
            out_t[i_out] = t
            out_x[i_out], out_v[i_out], out_a[i_out] = x, v, a
            # (in the run's switch states)
            p_last = powers(x, v, a, t, with_switch_states_py(sa, sw)) if energy else np.zeros(7)
            energy_columns_into(np.array(p_last, float), W, out_e[i_out])
            i_out += 1
    wall = time.perf_counter() - wall0
    # the stored times on the step grid t0 + k h (the compiled loop accumulates t + h)
    out_t[1:i_out] = t0_s + np.round((out_t[1:i_out] - t0_s) / h) * h
    if not energy:
        out_e[:] = np.nan
    msg = _status_message(status, stop)
    if status in (1, 2):
        msg = f"{msg} at t = {t:.6g} s (step {done + 1} of {n_steps}); results up to t = {out_t[i_out - 1]:.6g} s kept"
    elif status == 3:
        msg = f"{msg} at t = {out_t[i_out - 1]:.6g} s (step {done} of {n_steps}); results up to there kept"
    steady = None
    if check is not None:
        steady = check.outcome()
        if status == 0:
            msg = (
                f"complete: steady state after {steady.cycles} cycles, t = {steady.settling_time_s:.6g} s"
                if steady.settled
                else f"complete: no steady state within t_end = {t_end_s:.6g} s ({steady.cycles} cycles; last change "
                f"{steady.change[-1] if steady.cycles > 1 else float('nan'):.3g} > tolerance {steady_state.tolerance:g})"
            )
    return DynamicResult(
        out_t[:i_out],
        out_x[:i_out],
        out_v[:i_out],
        out_a[:i_out],
        out_e[:i_out],
        status,
        msg,
        wall,
        done,
        n_ref,
        n_it,
        _stop_signal(status, stop),
        steady,
        sw_log[: min(int(sw_count[0]), sw_log.shape[0])].copy(),
    )


class _SteadyCheck:
    """Per-cycle measures of a fixed-step run and the steady-state test (:class:`SteadyState`)."""

    #: fewest stored samples per cycle for the amplitude and RMS of a cycle
    MIN_SAMPLES = 8

    def __init__(self, ss: SteadyState, sa: SystemArrays, t0_s: float, h: float, output_every: int):
        self.ss = ss
        self.sa = sa
        self.t0 = t0_s
        self.h = h
        self.steps_per_cycle = max(1, int(round(ss.period_s / h)))
        per_cycle = ss.period_s / (h * output_every)
        if per_cycle < self.MIN_SAMPLES:
            raise ValueError(
                f"steady state: the period {ss.period_s:g} s holds {per_cycle:.3g} stored samples "
                f"(dt {h:g} s x output_every {output_every}); at least {self.MIN_SAMPLES} are needed: "
                f"lower output_every"
            )
        self.tip = 3 * sa.beam.lengths.shape[0] - 1
        self.lay = sa.layout
        self.v0 = sa.layout.zeros()  # positions only: zero rates
        self.amp: list[float] = []
        self.vrms: list[np.ndarray] = []
        self.change: list[float] = []
        self.settled_at = -1

    def _measures(self, t, x, v, k):
        """The tip amplitude and port-voltage RMS of cycle ``k`` (samples with t in [start, end])."""
        T = self.ss.period_s
        eps = 1e-9 * T
        # the stored times increase: the cycle's rows by bisection, not a scan of the whole history
        i0 = int(np.searchsorted(t, self.t0 + k * T - eps, side="left"))
        i1 = int(np.searchsorted(t, self.t0 + (k + 1) * T + eps, side="right"))
        pos = np.array([nodal_states(x[i], self.v0, self.sa)[0][self.tip, 0] for i in range(i0, i1)])
        amp = 0.5 * float(np.max(pos.max(axis=0) - pos.min(axis=0)))
        volt = v[i0:i1, self.lay.port]
        ts = t[i0:i1]
        if volt.shape[1] and ts.size > 1:
            # RMS over the cycle, trapezoidal in time
            ms = np.trapezoid(volt**2, ts, axis=0) / (ts[-1] - ts[0])
            vr = np.sqrt(np.maximum(ms, 0.0))
        else:
            vr = np.zeros(volt.shape[1])
        return amp, vr

    def update(self, t, x, v) -> bool:
        """Add the cycles complete in the stored samples; True once the run has settled."""
        T = self.ss.period_s
        n_done = int(np.floor((t[-1] - self.t0) / T + 1e-9)) if t.size else 0
        while len(self.amp) < n_done:
            amp, vr = self._measures(t, x, v, len(self.amp))
            self.amp.append(amp)
            self.vrms.append(vr)
            self.change.append(self._relative_change())
            k = len(self.amp)
            # two cycles in a row: a single small change can be a turning point of a beat
            if k >= self.ss.min_cycles and self.change[-1] < self.ss.tolerance and self.change[-2] < self.ss.tolerance:
                self.settled_at = k
                return True
        return False

    def _relative_change(self) -> float:
        """The last cycle's relative change of every measure, extrapolated geometrically (max over measures)."""
        if len(self.amp) < 2:
            return float("nan")
        # the last three cycles decide (the whole history is not rebuilt each cycle)
        vr = np.asarray(self.vrms[-3:])
        series = [np.asarray(self.amp[-3:])] + [vr[:, p] for p in range(vr.shape[1])]
        worst = 0.0
        for s in series:
            scale = max(abs(s[-1]), abs(s[-2]))
            if scale <= 1e-300:
                continue  # a measure that stays zero (an unloaded port) does not decide
            d = abs(s[-1] - s[-2]) / scale
            if s.size >= 3:
                prev = abs(s[-2] - s[-3]) / scale
                r = min(max(d / prev, 0.0), 0.99) if prev > 0 else 0.0
                d = d / (1.0 - r)
            worst = max(worst, d)
        return worst

    def outcome(self) -> SteadyStateOutcome:
        k = len(self.amp)
        settled = self.settled_at > 0
        return SteadyStateOutcome(
            settled,
            self.t0 + self.settled_at * self.ss.period_s if settled else float("nan"),
            k,
            self.ss.period_s,
            self.ss.tolerance,
            np.asarray(self.amp),
            np.asarray(self.vrms).reshape(k, self.lay.n_port),
            np.asarray(self.change),
        )


def _stop_signal(status: int, stop) -> int:
    """The signal that stopped the run; a KeyboardInterrupt raised by a handler counts as SIGINT."""
    if status != 3:
        return 0
    return stop.signum or SIGINT


def _status_message(status: int, stop) -> str:
    if status == 3 and stop.requested:
        return stop.reason
    return STATUS_TEXT[status]


def _simulate_adaptive(sa, x0, v0, t_end_s, integrator, newton, sc, t0_s, progress):
    ns = sa.layout.n_strain
    n = sa.layout.n
    if not t_end_s > t0_s:
        raise ValueError(f"t_end_s ({t_end_s}) must exceed the start time ({t0_s})")
    am, af, beta, gamma = integrator.coefficients
    x, v = _initial_state(sa, x0, v0, t0_s)
    wall0 = time.perf_counter()
    atol, xs, blocks = _newton_arrays(sa, newton)
    e_atol = np.full(n, sc.atol_other)
    e_atol[:ns] = sc.atol_strain
    chunks_t, chunks_x, chunks_v, chunks_a, chunks_e = [], [], [], [], []
    status = 0
    steps = rej = iters = 0
    with single_thread_blas(), stop_requests() as stop:
        a = consistent_acceleration(sa, x, v, t0_s)
        at = a.copy()
        T, U, Eel = powers(x, v, a, t0_s, sa)[:3]
        W = np.zeros(6)
        wbuf = np.full(7 * n, np.nan)
        e0 = np.array([[T, U, Eel] + [0.0] * (N_ENERGY_COLUMNS - 3)], float)
        chunks_t.append(np.array([t0_s]))
        chunks_x.append(x[None].copy())
        chunks_v.append(v[None].copy())
        chunks_a.append(a[None].copy())
        chunks_e.append(e0)
        settings = AdaptiveSettings(
            am,
            af,
            beta,
            gamma,
            float(newton.rtol),
            int(newton.max_iter),
            float(newton.contraction),
            float(newton.kappa),
            bool(newton.broyden),
            float(sc.rtol),
            e_atol,
            float(sc.dt_min_s),
            float(sc.dt_max_s),
            float(sc.safety),
            float(sc.shrink),
            float(sc.grow),
        )
        state = MarchState(x, v, a, at, np.zeros(n), W, wbuf, *_switch_state(sa))
        tol = Tolerances(atol, xs, blocks)
        t = t0_s
        h = integrator.dt_s
        try:
            while t < t_end_s - 1e-14:
                m = 2000
                out = Output(
                    np.zeros(m), np.zeros((m, n)), np.zeros((m, n)), np.zeros((m, n)), np.zeros((m, N_ENERGY_COLUMNS))
                )
                bt, bx, bv, ba, be = out
                status, k, t, i_out, h, nr, ni = march_adaptive(settings, state, t, h, t_end_s, tol, out, 0, m, sa)
                steps += k
                rej += nr
                iters += ni
                chunks_t.append(bt[:i_out])
                chunks_x.append(bx[:i_out])
                chunks_v.append(bv[:i_out])
                chunks_a.append(ba[:i_out])
                chunks_e.append(be[:i_out])
                if progress is not None:
                    el = time.perf_counter() - wall0
                    progress(t, steps / el if el > 0 else 0.0, t - t0_s, t_end_s - t0_s)
                if status != 0:
                    break
                if stop.requested and t < t_end_s - 1e-14:
                    status = 3
                    break
        except KeyboardInterrupt:  # a handler of the caller's raised: the chunks so far are kept
            status = 3
    wall = time.perf_counter() - wall0
    tt = np.concatenate(chunks_t)
    msg = _status_message(status, stop)
    if status in (1, 2):
        msg = f"{msg} at t = {t:.6g} s (error-controlled step {h:.3g} s); results up to t = {tt[-1]:.6g} s kept"
    elif status == 3:
        msg = f"{msg} at t = {tt[-1]:.6g} s; results up to there kept"
    return DynamicResult(
        tt,
        np.concatenate(chunks_x),
        np.concatenate(chunks_v),
        np.concatenate(chunks_a),
        np.concatenate(chunks_e),
        status,
        msg,
        wall,
        steps,
        rej,
        iters,
        _stop_signal(status, stop),
    )
