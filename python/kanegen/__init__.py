"""kanegen from Python: Kane's-method equations of motion generated and
compiled in Rust, with numpy arrays in and out.

>>> import kanegen
>>> top = kanegen.System("top", surface="bowl")
>>> run = top.simulate([1.5, 0, 0.05, 0, 0, 0, 0, 314], 1.0, grid=0.5)
>>> run.t.tolist()
[0.0, 0.5, 1.0]

Everything runs the same code as the `kanegen` command line: the same
numbers, the same error messages (raised as ``ValueError``, in Python
terms: ``params``, not ``--param``).

Ctrl-C during :meth:`System.simulate` or :func:`sweep` stops the run
within about 20 ms and raises ``KeyboardInterrupt`` as usual; the rows
computed before it are the exception's ``partial`` attribute (a
:class:`Trajectory` with ``status == -2``, or the sweep's finished runs).
"""

from __future__ import annotations

import io
import json

import numpy as np

from ._kanegen import NativeSystem, eq40_json, sweep_csv, systems_json

__all__ = ["System", "Trajectory", "systems", "sweep", "eq40"]


def systems():
    """The built-in systems: a list of dicts with ``name``, ``how`` (compiled
    or on the tape), ``doc``, ``state``, ``params`` (name, default, unit,
    doc), ``inputs`` and ``outputs`` (as ``kanegen systems --json``)."""
    return json.loads(systems_json())


def eq40():
    """The comparison of the paper's hand-derived eq. (40) with the
    generated partial linearization, term by term (as ``kanegen eq40
    --json``)."""
    return json.loads(eq40_json())


class Trajectory:
    """A run: ``t`` (k,), ``x`` (k, n) with ``state_names``, ``outputs``
    (k, m) with ``output_names``, ``events`` [(t, kind, detail)],
    ``status`` (0 finished, 1 stopped by a terminal event, -1 failed: the
    rows before the failure are kept, as ``solve_ivp`` keeps them; -2
    interrupted: only in the ``partial`` attribute of the
    ``KeyboardInterrupt``) and ``message``."""

    def __init__(self, d, state_names, output_names):
        self.t = d["t"]
        self.x = d["x"]
        self.outputs = d["outputs"]
        self.events = d["events"]
        self.status = d["status"]
        self.message = d["message"]
        self.steps = d["steps"]
        self.state_names = list(state_names)
        self.output_names = list(output_names)

    @property
    def success(self):
        """True unless the run failed (a terminal event is a success)."""
        return self.status >= 0

    def __getitem__(self, name):
        """A column by name: ``run["q1"]``, ``run["energy"]``, ``run["t"]``."""
        if name == "t":
            return self.t
        if name in self.state_names:
            return self.x[:, self.state_names.index(name)]
        if name in self.output_names:
            return self.outputs[:, self.output_names.index(name)]
        raise KeyError(name)

    def to_pandas(self):
        """A pandas DataFrame indexed by t with a column per state and
        output. pandas is optional: ``pip install './python[pandas]'``."""
        pd = _pandas()

        cols = {n: self.x[:, i] for i, n in enumerate(self.state_names)}
        cols.update({n: self.outputs[:, i] for i, n in enumerate(self.output_names)})
        return pd.DataFrame(cols, index=pd.Index(self.t, name="t"))

    def __repr__(self):
        return "Trajectory(%d rows, t = %g..%g, status %d: %s)" % (
            len(self.t),
            self.t[0] if len(self.t) else float("nan"),
            self.t[-1] if len(self.t) else float("nan"),
            self.status,
            self.message,
        )


def _pandas():
    try:
        import pandas as pd
    except ImportError as e:
        raise ImportError(
            "kanegen: DataFrames need pandas, which is optional: "
            "pip install 'kanegen[pandas]' (from a checkout: pip install './python[pandas]')"
        ) from e
    return pd


class System:
    """A mechanical system: ``System("top", surface="bowl", params={"m": 3.0})``,
    ``System("pendulum:3")``, ``System("rolling_disk")`` (names:
    :func:`systems`). For the top, ``surface`` is a built-in (bowl, flat,
    paraboloid, compiled) or an expression in x and y (derived now and run
    on the tape); ``params`` sets parameters (for other systems also
    constant inputs) by name; ``tape=True`` runs a compiled system on the
    tape."""

    def __init__(self, name="top", surface=None, params=None, tape=False):
        self._s = NativeSystem(name, surface, params, tape)

    @classmethod
    def from_autolev(cls, text, name="autolev", params=None):
        """The system an Autolev model file's ``text`` describes, derived
        now and run on the tape (``System("model.al")`` reads a file).
        ``ValueError`` names the line and column of a mistake."""
        self = cls.__new__(cls)
        self._s = NativeSystem.from_autolev(text, name, params)
        return self

    run_defaults = property(
        lambda self: {
            k: (v if k == "x0" or v is None else v[0]) for k, v in self._s.run_defaults.items()
        },
        doc="A model file's run defaults from its INPUT (x0, duration, step, rtol, atol; None where not given).",
    )

    name = property(lambda self: self._s.name, doc="The system's name.")
    state_names = property(lambda self: self._s.state_names, doc="State names, in order.")
    params = property(lambda self: self._s.params, doc="Parameter values by name.")
    input_names = property(lambda self: self._s.input_names, doc="Input names.")
    output_names = property(lambda self: self._s.output_names, doc="Output columns of a run.")

    def xdot(self, x, tau=0.0, inputs=None):
        """The state derivative for one state, shape (n,), or many, shape
        (k, n) (vectorized in Rust, the GIL released). The top takes the
        torque ``tau`` (or ``inputs=[tau]``); other systems take ``inputs``
        (default: their constant inputs) and refuse ``tau``."""
        return self._s.xdot(np.ascontiguousarray(x, dtype=float), tau, inputs)

    def mass_matrix(self, x):
        """The mass matrix of the independent speeds at one state."""
        return self._s.mass_matrix(np.ascontiguousarray(x, dtype=float))

    def inverse_dynamics(self, x, a, inputs=None):
        """``M(x) a - f(x)`` at one state and accelerations ``a`` (one per
        speed): for a robot from URDF, the joint efforts that give ``a``
        (``inputs``, the efforts, zero unless given). Not for the top."""
        return self._s.inverse_dynamics(
            np.ascontiguousarray(x, dtype=float), [float(v) for v in a], inputs
        )

    def energy(self, x):
        """Total energy at one state or many (an array)."""
        return self._s.energy(np.ascontiguousarray(x, dtype=float))

    def simulate(self, x0=None, duration=None, **kw):
        """Integrate from ``x0`` over ``[0, duration]``; returns a
        :class:`Trajectory`. A model file's INPUT gives the defaults of
        ``x0``, ``duration``, ``grid`` (INTEGSTP), ``rtol`` and ``atol``
        (:attr:`run_defaults`); the built-ins need ``x0`` and ``duration``. Keywords: ``rtol``, ``atol`` (1e-10), ``method``
        (dop853, dopri5, rk4 with ``step``), ``t_eval`` (times) or ``grid``
        (spacing), ``max_steps``; for the top also ``powered``, ``model``
        (full, eq40, eq40-corrected), ``fall_limit``, ``mu_s``,
        ``stop_on_slip``, ``orientation`` (euler123, quaternion),
        ``contact`` (rolling, coulomb with ``friction="smooth"``), ``mu_k``,
        ``v_eps`` (docs/tops.md: the tippe top). A run that fails part-way returns the rows before
        the failure with ``status == -1`` and the reason in ``message``.
        ``t_eval`` and ``grid`` may ask for at most 2e6 rows (``ValueError``
        otherwise, before the run). Ctrl-C raises ``KeyboardInterrupt``
        within about 20 ms; its ``partial`` attribute is the
        :class:`Trajectory` so far (``status == -2``)."""
        d = self.run_defaults
        if x0 is None:
            x0 = d["x0"]
        if duration is None:
            duration = d["duration"]
        if x0 is None or duration is None:
            raise ValueError(
                "x0 and duration: required (%s has no INPUT defaults for %s)"
                % (self.name, "x0" if x0 is None else "TFINAL")
            )
        for k, v in (("rtol", d["rtol"]), ("atol", d["atol"])):
            if v is not None and k not in kw:
                kw[k] = v
        if d["step"] is not None and kw.get("grid") is None and kw.get("t_eval") is None:
            kw["grid"] = d["step"]
        if kw.get("t_eval") is not None:
            kw["t_eval"] = [float(v) for v in np.asarray(kw["t_eval"], dtype=float).ravel()]
        x0 = [float(v) for v in np.asarray(x0, dtype=float).ravel()]
        try:
            d = self._s.simulate(x0, float(duration), **kw)
        except BaseException as e:
            # Ctrl-C: the rows so far, as a Trajectory
            if isinstance(getattr(e, "partial", None), dict):
                p = e.partial
                e.partial = Trajectory(
                    p,
                    p.get("state_names", self.state_names),
                    p.get("output_names", self.output_names),
                )
            raise
        # a run of the top in quaternion coordinates or under the smooth
        # friction law has columns of its own
        return Trajectory(
            d, d.get("state_names", self.state_names), d.get("output_names", self.output_names)
        )

    def __repr__(self):
        return "System(%r: %s)" % (self.name, ", ".join(self.state_names))


def sweep(params, *, as_frame=True, **kw):
    """Many runs of the top in parallel (Rust threads, the GIL released),
    one row per run, as ``kanegen sweep``: ``params`` like
    ``["q1=0.5:2.5:11", "u5=150..320"]`` (with ``samples=``), and
    ``case``, ``powered``, ``duration``, ``surface``, ``seed``,
    ``threads``, ``mu_s``, ``stop_on_slip``, ``rtol``, ``atol``,
    ``model``. Returns a pandas DataFrame (``as_frame=False``: a dict of
    numpy arrays and lists; pandas is optional: ``pip install
    './python[pandas]'``); the CSV text is the command line's, byte for
    byte (``sweep_csv``). Ctrl-C raises ``KeyboardInterrupt`` within about
    20 ms; its ``partial`` attribute holds the runs finished before it, in
    the same form (a DataFrame or a dict)."""
    try:
        text = sweep_csv(list(params), **kw)
    except BaseException as e:
        if isinstance(getattr(e, "partial", None), str):
            e.partial = _columns(e.partial, as_frame)
        raise
    return _columns(text, as_frame)


def _columns(text, as_frame):
    """The sweep's CSV text as a DataFrame or a dict of columns."""
    import csv

    rows = list(csv.reader(io.StringIO(text)))
    header, body = rows[0], rows[1:]
    cols = {}
    for i, name in enumerate(header):
        vals = [r[i] for r in body]
        if name in ("outcome", "detail"):
            cols[name] = vals
        else:
            cols[name] = np.array([float(v) if v != "" else np.nan for v in vals])
    if not as_frame:
        return cols
    return _pandas().DataFrame(cols, columns=header)
