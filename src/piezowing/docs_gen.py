"""User guide generated from the code: the command reference from the typer app of
:mod:`piezowing.cli` (every command, its summary, every argument and option with its help) and
the case-file reference from the JSON Schema of :class:`piezowing.case.Case`.

``python -m piezowing.docs_gen`` rewrites ``docs/user_guide.md``; a test checks it is up to date.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

__all__ = ["case_reference_markdown", "command_reference_markdown", "user_guide_markdown", "write_user_guide"]

#: unit suffixes of field names (longest match first), in words
_UNITS = [
    ("_C_m2", "C/m^2"),
    ("_F_m", "F/m"),
    ("_kg_m3", "kg/m^3"),
    ("_kg_m", "kg/m"),
    ("_m_s2", "m/s^2"),
    ("_Nm_m", "N m/m"),
    ("_N_m", "N/m"),
    ("_m_s", "m/s"),
    ("_Nm2", "N m^2"),
    ("_Nm", "N m"),
    ("_1_s", "1/s"),
    ("_per_rad2", "1/rad^2"),
    ("_per_rad", "1/rad"),
    ("_V_m", "V/m"),
    ("_ohm", "ohm"),
    ("_Hz", "Hz"),
    ("_hz", "Hz"),
    ("_deg", "deg"),
    ("_rad", "rad"),
    ("_m_V", "m/V"),
    ("_m2_N", "m^2/N"),
    ("_Pa", "Pa"),
    ("_H", "H"),
    ("_V", "V"),
    ("_N", "N"),
    ("_m", "m"),
    ("_s", "s"),
]
_UNITS.sort(key=lambda p: -len(p[0]))

_CONSTRAINTS = [
    ("exclusiveMinimum", "> {}"),
    ("minimum", ">= {}"),
    ("exclusiveMaximum", "< {}"),
    ("maximum", "<= {}"),
    ("minLength", "length >= {}"),
    ("maxLength", "length <= {}"),
    ("pattern", "matches `{}`"),
]


def _units(name: str) -> str:
    if name.startswith("Ixx") or name.startswith("Iyy") or name.startswith("Izz"):
        return "kg m"
    for suf, u in _UNITS:
        if name.endswith(suf):
            return u
    return ""


def _anchor(model: str) -> str:
    return model.lower()


def _ref_name(ref: str) -> str:
    return ref.rsplit("/", 1)[-1]


def _type(sch: dict, refs: list[str]) -> str:
    """Human-readable type of a schema node; referenced models are appended to ``refs``."""
    if "$ref" in sch:
        n = _ref_name(sch["$ref"])
        refs.append(n)
        return f"[{n}](#{_anchor(n)})"
    if "oneOf" in sch or "anyOf" in sch:
        alts = sch.get("oneOf") or sch.get("anyOf")
        parts = [_type(a, refs) for a in alts]
        txt = " or ".join(dict.fromkeys(parts))
        if "discriminator" in sch:
            txt += f" (chosen by `{sch['discriminator']['propertyName']}`)"
        return txt
    if "const" in sch:
        return f"`{json.dumps(sch['const'])}`"
    if "enum" in sch:
        return "one of " + ", ".join(f"`{json.dumps(v)}`" for v in sch["enum"])
    t = sch.get("type")
    if t == "array":
        if "prefixItems" in sch:
            items = [_type(i, refs) for i in sch["prefixItems"]]
            if len(set(items)) == 1:
                return f"list of {len(items)} {items[0]}s"
            return "[" + ", ".join(items) + "]"
        inner = _type(sch.get("items", {}), refs) if sch.get("items") else "value"
        txt = f"list of {inner}"
        lims = []
        if "minItems" in sch:
            lims.append(f"at least {sch['minItems']}")
        if "maxItems" in sch:
            lims.append(f"at most {sch['maxItems']}")
        return txt + (f" ({', '.join(lims)})" if lims else "")
    if t == "object":
        ap = sch.get("additionalProperties")
        if isinstance(ap, dict):
            return f"mapping of string to {_type(ap, refs)}"
        return "mapping"
    names = {"number": "number", "integer": "integer", "string": "string", "boolean": "boolean", "null": "null"}
    if isinstance(t, list):
        return " or ".join(names.get(x, x) for x in t)
    return names.get(t, t or "any")


def _constraints(sch: dict) -> list[str]:
    out = []
    for alt in [sch] + list(sch.get("anyOf", [])):
        for key, fmt in _CONSTRAINTS:
            if key in alt:
                out.append(fmt.format(alt[key]))
    return out


def _default(name: str, sch: dict, required: bool) -> str:
    if required:
        return "**required**"
    if "default" in sch:
        return f"`{json.dumps(sch['default'])}`"
    return "(empty)"  # default_factory


def _cell(text: str) -> str:
    return re.sub(r"\s+", " ", str(text)).replace("|", "\\|").strip()


def _model_table(props: dict, required: set[str], refs: list[str]) -> list[str]:
    lines = ["| field | type | default | units | description |", "|---|---|---|---|---|"]
    for fname, sch in props.items():
        typ = _type(sch, refs)
        cons = _constraints(sch)
        if cons:
            typ += " (" + ", ".join(cons) + ")"
        desc = sch.get("description", "")
        lines.append(
            f"| `{fname}` | {_cell(typ)} | {_cell(_default(fname, sch, fname in required))} | "
            f"{_cell(_units(fname))} | {_cell(desc)} |"
        )
    return lines


def case_reference_markdown() -> str:
    """Markdown reference of every case-file field: name, type (with constraints), default,
    units (from the field-name suffix) and description, one section per model, starting at
    the top level of a case."""
    from .case import Case

    schema = Case.model_json_schema()
    defs = schema.get("$defs", {})
    out = [
        "## Case file reference",
        "",
        "Generated from `Case.model_json_schema()` by `piezowing.docs_gen` (run "
        "`python -m piezowing.docs_gen` after changing `case.py`). Unknown keys are errors in every section. "
        "Units follow from the field-name suffix (`_m`, `_N`, `_Nm2`, `_kg_m3`, ...).",
        "",
    ]
    refs: list[str] = []
    out.append("### Case (top level)")
    out.append("")
    if schema.get("description"):
        out += [_cell(schema["description"]), ""]
    out += _model_table(schema["properties"], set(schema.get("required", [])), refs)
    out.append("")
    done: set[str] = set()
    while refs:
        name = refs.pop(0)
        if name in done or name not in defs:
            continue
        done.add(name)
        d = defs[name]
        out.append(f'### {name}<a id="{_anchor(name)}"></a>')
        out.append("")
        if d.get("description"):
            out += [d["description"].strip(), ""]
        new: list[str] = []
        out += _model_table(d.get("properties", {}), set(d.get("required", [])), new)
        refs += [r for r in new if r not in done]
        out.append("")
    missing = sorted(set(defs) - done)
    for name in missing:  # models not reachable from the top (should not happen)
        d = defs[name]
        out += [f'### {name}<a id="{_anchor(name)}"></a>', ""]
        out += _model_table(d.get("properties", {}), set(d.get("required", [])), [])
        out.append("")
    return "\n".join(out).rstrip() + "\n"


_HEAD = """# piezowing user guide

piezowing reads a *case* (YAML), runs one analysis (static, modal, dynamic, frequency response
or flutter) and writes an xarray Dataset to netCDF. This guide lists the commands and then every
field of a case file.

"""


def _metavar(param) -> str:
    """CASE for an argument, the long option's name for an option (``--out-dir`` DIR... OUT_DIR)."""
    if param.metavar:
        return param.metavar
    if param.param_type_name == "option":
        return max(param.opts, key=len).lstrip("-").replace("-", "_").upper()
    return param.name.upper()


def _default_text(param) -> str:
    d = param.default
    if param.required or d is None or getattr(param, "is_flag", False):
        return ""
    return f"`{d}`"


def command_reference_markdown() -> str:
    """Markdown reference of every command of ``piezowing``, generated from the typer app: a
    table of the commands with their usage and one-line summary, then per command a table of
    its arguments and options with their help and defaults."""
    import typer.main

    from .cli import app

    group = typer.main.get_command(app)
    out = [
        "## Commands",
        "",
        "Generated from the command line by `piezowing.docs_gen` (`piezowing COMMAND --help` prints the "
        "whole description of a command).",
        "",
        "| command | what it does |",
        "|---|---|",
    ]
    details: list[str] = []
    for name, cmd in visible_commands(group):
        usage = command_usage(name, cmd)
        summary = (cmd.help or "").strip().split("\n\n")[0]
        out.append(f"| `{usage}` | {_cell(summary)} |")
        details += [f"### piezowing {name}", "", f"`{usage}`", "", _cell(summary), ""]
        if not cmd.params:
            continue
        details += parameter_table(cmd) + [""]
    return "\n".join(out + [""] + details).rstrip() + "\n"


def visible_commands(group):
    """(name, click command) of the command group's commands that are not hidden."""
    return [(name, cmd) for name, cmd in group.commands.items() if not getattr(cmd, "hidden", False)]


def command_usage(name: str, cmd) -> str:
    """``piezowing NAME ARG [OPTIONAL] [OPTIONS]`` of a click command."""
    args = [p for p in cmd.params if p.param_type_name == "argument"]
    has_opts = any(p.param_type_name == "option" for p in cmd.params)
    return " ".join(
        ["piezowing", name]
        + [_metavar(a) if a.required else f"[{_metavar(a)}]" for a in args]
        + (["[OPTIONS]"] if has_opts else [])
    )


def parameter_table(cmd) -> list[str]:
    """The Markdown rows (header included) of a command's arguments and options."""
    rows = ["| argument or option | help | default |", "|---|---|---|"]
    for p in cmd.params:
        if p.param_type_name == "argument":
            rows.append(
                f"| `{_metavar(p)}`{'' if p.required else ' (optional)'} | {_cell(getattr(p, 'help', '') or '')} | |"
            )
    for p in cmd.params:
        if p.param_type_name == "option":
            flags = ", ".join(sorted(p.opts, key=len))
            flags = f"`{flags}`" if getattr(p, "is_flag", False) else f"`{flags} {_metavar(p)}`"
            req = " **required**" if p.required else ""
            rows.append(f"| {flags}{req} | {_cell(p.help or '')} | {_cell(_default_text(p))} |")
    return rows


_INTRO = """Exit codes: 0 done; 2 bad input (case file, arguments or output path: the message names the
field and the reason); 1 failed or incomplete solve, a result that cannot be written, or an
energy balance that is mostly residual; 128 + N stopped by signal N (130 Ctrl-C, 143 SIGTERM,
129 SIGHUP).

## Results are kept, and flagged when they are not to be trusted

- **Output paths are checked before the run**: `-o` must be a `.nc` file name (not a folder,
  not the case file itself) in a folder that exists or can be created and accepts files;
  `plot`/`vtk -o` and `flutter --plot` must be folders. A bad path is exit 2 at once.
- **Writes are atomic**: a result is written to a temporary file in the target's folder,
  flushed to the disk and renamed over the target. A failed write (a full disk) or an
  interrupted one leaves any previous file of that name as it was and no temporary file.
- **Stopping a run**: Ctrl-C, SIGTERM (batch schedulers, `docker stop`) and SIGHUP (a closed
  terminal) stop a dynamic run at its next chunk of steps (every 2,000 steps); the steps
  computed so far, down to the last accepted step, are written with `attrs complete = 0`,
  the reason in `attrs status` and the signal in `attrs stop_signal`. A flutter sweep keeps
  the speeds computed so far the same way. Further signals during the write are held until
  the file is complete. A signal before anything was computed ends the process with one line.
- **Incomplete results are announced**: `rms`, `plot`, `vtk` and the Python readers
  (`piezowing.results.load`, `rms`, `plot_result`, `write_vtk_series`) warn when a result is
  marked incomplete.
- **Energy balance**: a dynamic result carries `attrs energy_balance_relative`, the largest
  energy-balance residual over the largest gross energy stored or exchanged. Above
  `energy_balance_rtol` = 0.05 the run is flagged (`energy_balance_ok = 0`, a warning);
  above 0.25 (the residual is a large part of the energy exchanged, as with absurd inputs; the
  measure saturates at 0.5 when a damper's work is all created energy) the command line also
  exits 1. Converged runs of the built-in cases close to 1e-7 - 7e-3 (the 100 s limit cycle at
  its default step: 3.2e-3); the integrator's own dissipation is part of the balance and is
  reported as `numerical_dissipation`.
- **Stability of equilibria**: a static result carries `attrs stable`, `n_unstable` and
  `min_stiffness_eigenvalue` (the lowest eigenvalue of the tangent relative to the elastic
  stiffness: 1 elastic only, 0 neutral, < 0 unstable); an unstable equilibrium is a warning.
  A modal analysis about an unstable state reports its imaginary frequencies as negative and
  says so.

## What a result holds, and in which frame

- **Positions are in the root frame B**: `node_position`, `tip_position`, `node_velocity` (and
  `node_frame`) are resolved in B, fixed to the clamped root (origin at the root, x along the
  undeformed reference line), the frame the case's gravity, load and base-excitation vectors are
  given in. Under base excitation (the shaker cases) B translates with the root: positions and
  velocities are relative to the moving root, not inertial (the base motion enters as the
  inertial load -m a_base). Each of these variables says so in `attrs frame` and `frame_note`.
- **Modes are numbered from 1 in printed output** (`piezowing modes`, the `run` summary) and in
  the `mode_number` coordinate of a modal result; the `mode` dimension itself counts from 0
  (`ds.isel(mode=0)` is mode 1). Each mode has a label (`mode_label`: flat bending, chordwise
  bending, torsion or extension), the strain component with the largest part of its strain
  energy; the four fractions are `energy_fraction` (mode, component).
- **Electrical ports**: static, modal and dynamic results carry `port_capacitance` (port, F)
  and `port_coupling` (port, element, component: the coupling vector B, C for eps_x and C m
  for curvatures); `piezowing validate` prints them per port. A modal result carries
  `coupling_k2` (mode), the electromechanical coupling coefficient k^2 = (omega_oc^2 -
  omega_sc^2) / omega_sc^2 from the short- and open-circuit modes, which `piezowing modes`
  prints as its fourth column.
- **Harvested power**: `piezowing power RESULT --from T0 --to T1` prints the mean power per port
  and the total (W): the time average of v i (trapezoidal), V_rms^2 / R for a resistor, as
  papers report it; in Python `piezowing.results.mean_power(ds, t0, t1)`. `rms --var power` is
  the RMS of the instantaneous power, a different number (it says so).

Every command has `--help`.

"""


#: worked examples: each ``<!-- example: name -->`` marker is followed by a complete case in a
#: yaml block, which tests/test_user_guide_examples.py runs and checks against the text's numbers
_EXAMPLES = """## Worked examples

### Point masses: a bimorph harvester with a tip mass

`beam.point_masses` attaches rigid bodies to nodes: a tip mass, a store, an engine. Each has a
mass, the offset of its centre of mass from the node in the node's frame (`offset_m`: x along the
beam, y towards the leading edge, z up) and, optionally, its inertia tensor about its centre of
mass (`inertia`, kg m^2; omitted: a point mass). The body enters the mass matrix, gravity, the
inertial load of base excitation and the kinetic energy (theory, section 4). Here Erturk and
Inman's PZT-5A bimorph (brass 0.14 mm between two 0.26 mm layers, 50.8 mm x 31.8 mm, the layers
oppositely poled and wired in series) carries 12 g at its tip, with a first-mode damping ratio of
0.027 as stiffness-proportional damping (`damping_s` = 2 x 0.027 / omega_1). Its first
short-circuit frequency is 45.72 Hz (118.6 Hz without the mass; Erturk and Inman's distributed
model with the tip mass gives 45.70 Hz), and across 1 MOhm the voltage peaks at 105.2 V per g at
48.05 Hz (the distributed model: 105.2 V/g).

<!-- example: tip_mass -->
```yaml
name: bimorph_tip_mass
beam:
  segments:
  - length_m: 0.0508
    n_elements: 20
    damping_s: 1.8805e-4
    stiffness: {K11_N: 1.559e+6, K22_Nm2: 0.025283, K33_Nm2: 0.050567, K44_Nm2: 131.4}
    inertia: {mass_per_length_kg_m: 0.16905, Ixx_kg_m: 2.0e-12, Iyy_kg_m: 1.0e-12, Izz_kg_m: 1.0e-12}
  point_masses:
  - {name: tip mass, node: tip, mass_kg: 0.012}
harvesters:
- name: bimorph
  per_element: false
  layer_connection: series
  layers:
  - {e31_C_m2: -12.54, eps33_F_m: 1.3555e-8, thickness_m: 2.6e-4, width_m: 0.0318, z_offset_m: 2.0e-4}
  - {e31_C_m2: -12.54, eps33_F_m: 1.3555e-8, thickness_m: 2.6e-4, width_m: 0.0318, z_offset_m: -2.0e-4,
     poling_sign: -1}
circuits:
- {kind: resistor, harvesters: [bimorph], resistance_ohm: 1.0e+5}
analysis:
  kind: frequency_response
  frequency_hz: {start: 40.0, stop: 55.0, n: 301, spacing: linear}
  input: {kind: base_acceleration, direction: [0.0, 0.0, 1.0]}
  resistances_ohm: [1.0e+3, 1.0e+6]
  about: undeformed
```

### Strains, fields and limits

Every static and dynamic result carries the axial fibre strains of the piezo layers
(`piezo_strain_mid` at each layer's mid-plane, `piezo_strain_extreme` at its corner of largest
magnitude; dims element x piezo_layer, with time in a dynamic result), the field across each
layer (`piezo_field`, V/m: the port voltage over the layer's thickness, halved for two layers
in series) and the beam's extreme fibre strain (`beam_strain_extreme`: from a layup's layers,
or at `limits.beam_fibre_z_m` on a section given by stiffness; NaN otherwise). The fibre at
height z and chordwise offset y has the strain eps_x + z kappa_y - y kappa_z. An optional
`limits` section states limits; the run reports, per limit, `attrs limit_<q>_max_ratio`,
`_exceeded`, `_element`, `_layer` and, in a dynamic run, `_first_time_s` (interpolated between
output samples) with `_first_element` / `_first_layer`, and warns once per exceeded limit
(`piezowing.strains.LimitExceededWarning`; the command line prints `warning: limit exceeded:
...`). Here a tip force ramped at 13.55 N/s bends a 0.5 m strip (EI = 50 N m^2) whose piezo
layer's outer fibre sits 10.25 mm above the axis: the root element's fibre reaches 1e-3 at
t = 0.8 s (quasi-statically M = P (L - l/2), strain M z / EI) and the beam's fibres at 8 mm
reach 5e-4 at 0.5125 s.

<!-- example: limits -->
```yaml
name: strip_limits
beam:
  segments:
  - length_m: 0.5
    n_elements: 5
    damping_s: 0.001
    stiffness: {K11_N: 1.0e8, K22_Nm2: 20.0, K33_Nm2: 50.0, K44_Nm2: 1.0e4}
    inertia: {mass_per_length_kg_m: 0.2, cg_offset_y_m: 0.0, cg_offset_z_m: 0.0,
              Ixx_kg_m: 2.0e-5, Iyy_kg_m: 1.0e-6, Izz_kg_m: 1.9e-5}
loads:
  point:
  - node: tip
    force_N: [0.0, 0.0, 1.0]
    time: {kind: table, t_s: [0.0, 1.0], value: [0.0, 13.55]}
harvesters:
- name: pzt
  structure: unchanged
  layers:
  - {e31_C_m2: -10.4, eps33_F_m: 1.33e-8, thickness_m: 5.0e-4, width_m: 0.02, z_offset_m: 0.01}
circuits:
- kind: short
limits:
  piezo_max_strain: 1.0e-3
  beam_allowable_strain: 5.0e-4
  beam_fibre_z_m: 0.008
analysis: {kind: dynamic, t_end_s: 1.0, dt_s: 0.001, output_every: 10}
```

`piezowing run strip.yaml -o strip.nc` prints two lines such as `warning: limit exceeded: piezo
strain reached 1.25 x limits.piezo_max_strain (0.001) at element 0, layer pzt.layers[0], t = 1
s; first exceeded at t = 0.801 s (element 0, layer pzt.layers[0])`; in Python,
`ds.attrs["limit_piezo_strain_first_time_s"]` is 0.801 s (0.8 s quasi-statically: the 35 Hz
strip lags the ramp by about a millisecond).

### Profile drag

`aerodynamics.drag_cd0` (and optionally `drag_cd2_per_rad2`, the polar cd = cd0 + cd2
alpha_eff^2 with alpha_eff the effective angle of attack from the zero-lift line) adds a drag
1/2 rho |V|^2 c cd per unit span along the local relative airflow of every strip, at the
reference axis; its work is part of `work_external`, so the energy balance includes it. The
induced drag of the inflow model is always included; the default cd0 = 0 adds nothing. Here a
2 m wing at zero lift (chord 0.2 m, 30 m/s, sea-level density, cd0 = 0.01) carries
q = 1/2 rho U^2 c cd0 = 1.1025 N/m, which bends it chordwise: the root element's chordwise
moment (`section_loads`, component `kappa_z`) is the element average of q (L - s)^2 / 2,
q (L^3 - (L - l)^3) / (6 l) = 2.0966 N m, plus q l^2 / 48 = 2.3e-4 N m from lumping each strip's
load on its element's three nodes: 2.0968 N m in magnitude.

<!-- example: drag -->
```yaml
name: wing_profile_drag
beam:
  segments:
  - length_m: 2.0
    n_elements: 20
    stiffness: {K11_N: 1.0e8, K22_Nm2: 1.0e4, K33_Nm2: 1.0e4, K44_Nm2: 1.0e6}
    inertia: {mass_per_length_kg_m: 0.5, cg_offset_y_m: 0.0, cg_offset_z_m: 0.0,
              Ixx_kg_m: 2.0e-3, Iyy_kg_m: 1.0e-5, Izz_kg_m: 1.99e-3}
aerodynamics:
  speed_m_s: 30.0
  density_kg_m3: 1.225
  chord_m: 0.2
  reference_axis_from_le_m: 0.05
  drag_cd0: 0.01
analysis: {kind: static}
```

"""


def user_guide_markdown() -> str:
    """The whole of ``docs/user_guide.md``."""
    return _HEAD + command_reference_markdown() + "\n" + _INTRO + _EXAMPLES + case_reference_markdown()


def default_path() -> Path:
    return Path(__file__).resolve().parents[2] / "docs" / "user_guide.md"


def write_user_guide(path: Path | None = None) -> Path:
    path = Path(path) if path else default_path()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(user_guide_markdown())
    return path


if __name__ == "__main__":  # pragma: no cover
    print(write_user_guide(Path(sys.argv[1]) if len(sys.argv) > 1 else None))
