"""The reduced equations of each contact mode, as formulas (plain text or LaTeX).

What ``rollerblader equations --mode MODE`` prints, and what ``docs/derivation.md`` shows.
Every formula is computed here from :mod:`rollerblader.model.symbolic`; nothing is typed.
The connection is printed as the linear system that defines it (with its determinant,
which vanishes exactly at the singular configurations) rather than as the expanded
inverse, whose entries run to pages.

Deriving a mode takes SymPy up to half a minute, so :func:`render`'s text is cached on
disk, in the user cache folder (``$ROLLERBLADER_CACHE_DIR``, else
``$XDG_CACHE_HOME/rollerblader``, else ``~/.cache/rollerblader``), under a key that hashes
the deriving sources and SymPy's version: any edit to them derives afresh.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import sympy as sp

from . import symbolic as S

# The modules whose text determines the equations (the cache key hashes them).
DERIVING_SOURCES = (Path(S.__file__), Path(__file__))


@dataclass(frozen=True)
class ModeEquations:
    """Symbolic pieces of the reduced dynamics of one mode (body frame, shape r).

    Attributes
    ----------
    mode : str
        The contact mode (``both``, ``left``, ``right``, ``none``).
    lagrangian : sympy.Expr
        The reduced Lagrangian l(r, xi, rdot) [J].
    constraints : sympy.Matrix
        The one-forms of the blades down, one row each.
    basis : sympy.Matrix, shape (3, k)
        Z(r), the basis of S_q (body twists).
    momenta : sympy.Matrix, shape (k, 1)
        p = Z^T dl/dxi.
    system : sympy.Matrix
        S(r) in S(r) xi = R(r) rdot + [0; p].
    system_rhs : sympy.Matrix
        R(r).
    determinant : sympy.Expr
        det S(r); zero at the singular configurations.
    body_momentum : sympy.Matrix, shape (3, 1)
        mu = dl/dxi [kg m/s, kg m/s, kg m^2/s].
    momentum_rate : sympy.Matrix, shape (k, 1)
        dp_j/dt = mu . (dZ_j/dt + [xi, Z_j]) (paper Eq. 11).
    """

    mode: str
    lagrangian: sp.Expr  # l(r, xi, rdot)
    constraints: sp.Matrix  # world one-forms of the blades down (rows)
    basis: sp.Matrix  # Z(r), 3 x k
    momenta: sp.Matrix  # p = Z^T dl/dxi, k x 1
    system: sp.Matrix  # S(r) in S(r) xi = R(r) rdot + [0; p]
    system_rhs: sp.Matrix  # R(r)
    determinant: sp.Expr  # det S(r)
    body_momentum: sp.Matrix  # mu = dl/dxi
    momentum_rate: sp.Matrix  # dp_j/dt = mu . (dZ_j/dt + [xi, Z_j])


def _light(e):
    return sp.trigsimp(sp.expand(e))


@cache
def mode_equations(mode: str) -> ModeEquations:
    """The symbolic reduced equations of ``mode`` (cached; a few seconds)."""
    if mode not in S.MODES:
        raise ValueError(f"mode: got {mode!r}, expected one of {list(S.MODES)}")
    s = S.symbols()
    return reduce_mode(mode, S.body_mass_matrix(), S.body_constraints(), S.fibre_basis(mode),
                       s.r, s.rd, s.xi, S.constraint_forms())


def reduce_mode(mode: str, Mb: sp.Matrix, Ab: sp.Matrix, Z: sp.Matrix, r, rd, xi,
                omega: sp.Matrix) -> ModeEquations:
    """The reduced equations of one mode from the body-frame mass matrix and constraints
    (shared by the fixed-blade model and the steerable one, :mod:`.steer`).

    Parameters
    ----------
    mode : str
        "both", "left", "right" or "none".
    Mb : sympy.Matrix, shape (3 + n, 3 + n)
        Mass matrix in the coordinates (xi, rdot) (n shape variables).
    Ab : sympy.Matrix, shape (2, 3 + n)
        The blades' constraint rows in the same coordinates.
    Z : sympy.Matrix, shape (3, k)
        A basis of S_q (body twists).
    r, rd : tuple of sympy.Symbol
        The shape variables and their rates.
    xi : tuple of sympy.Symbol
        The body velocity (xi_x, xi_y, xi_theta).
    omega : sympy.Matrix, shape (2, 3 + 3 + n)
        The world-frame constraint one-forms.

    Returns
    -------
    ModeEquations
    """
    xi = sp.Matrix(xi)
    rd = sp.Matrix(rd)
    blades = S.MODE_BLADES[mode]
    v = sp.Matrix.vstack(xi, rd)
    lag = _light((v.T * Mb * v)[0] / 2)
    mu = (Mb[:3, :3] * xi + Mb[:3, 3:] * rd).applyfunc(_light)
    p = (Z.T * mu).applyfunc(_light)
    rows = [Ab[i, :3] for i in blades]
    Smat = sp.Matrix.vstack(*(rows + [(Z.T * Mb[:3, :3]).applyfunc(_light)]))
    R = sp.Matrix.vstack(*([-Ab[i, 3:] for i in blades]
                           + [(-Z.T * Mb[:3, 3:]).applyfunc(_light)]))
    det = sp.factor(_light(Smat.det(method="berkowitz")))
    Zdot = Z.jacobian(sp.Matrix(r)) * rd if Z.cols == 1 else sp.Matrix.hstack(
        *[Z[:, j].jacobian(sp.Matrix(r)) * rd for j in range(Z.cols)])
    rates = []
    for j in range(Z.cols):
        z = Z[:, j]
        bracket = sp.Matrix([xi[2] * (-z[1]) - z[2] * (-xi[1]),
                             xi[2] * z[0] - z[2] * xi[0], 0])
        rates.append(_light((mu.T * (Zdot[:, j] + bracket))[0]))
    cons = (sp.Matrix.vstack(*[omega[i, :] for i in blades]) if blades
            else sp.zeros(0, omega.cols))
    return ModeEquations(mode, lag, cons, Z, p, Smat, R, det, mu, sp.Matrix(rates))


def cache_dir() -> Path:
    """The folder of the on-disk derivation cache (see the module's docstring).

    Returns
    -------
    Path
        ``$ROLLERBLADER_CACHE_DIR``, else ``$XDG_CACHE_HOME/rollerblader``, else
        ``~/.cache/rollerblader`` (it need not exist yet).
    """
    env = os.environ.get("ROLLERBLADER_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "rollerblader"


def derivation_key(sources: tuple[Path, ...] = DERIVING_SOURCES) -> str:
    """The cache key of the derivation.

    Parameters
    ----------
    sources : tuple of Path
        The files whose text determines the equations (default: this module and
        :mod:`rollerblader.model.symbolic`).

    Returns
    -------
    str
        16 hex digits of a SHA-256 over SymPy's version and the sources' names and bytes.
    """
    h = hashlib.sha256(sp.__version__.encode())
    for src in sources:
        h.update(src.name.encode())
        h.update(src.read_bytes())
    return h.hexdigest()[:16]


def _check(mode: str, fmt: str) -> None:
    from .._validation import ParameterError

    if mode not in S.MODES:
        raise ParameterError("mode", mode, f"one of {', '.join(S.MODES)}")
    if fmt not in ("text", "latex"):
        raise ParameterError("format", fmt, "'text' or 'latex'")


def _cache_file(mode: str, fmt: str) -> Path:
    return cache_dir() / f"equations-{derivation_key()}-{mode}.{'tex' if fmt == 'latex' else 'txt'}"


def is_cached(mode: str, fmt: str = "text") -> bool:
    """Whether :func:`render` will read ``(mode, fmt)`` from the on-disk cache.

    Parameters
    ----------
    mode : str
        "both", "left", "right" or "none".
    fmt : str
        "text" or "latex".

    Returns
    -------
    bool
        True when the cached document of the current sources exists.
    """
    _check(mode, fmt)
    try:
        return _cache_file(mode, fmt).is_file()
    except OSError:
        return False


def render(mode: str, fmt: str = "text") -> str:
    """All equations of ``mode`` as one document.

    Parameters
    ----------
    mode : str
        The contact mode: "both", "left", "right" or "none" (the blades down).
    fmt : str
        "text" or "latex".

    Returns
    -------
    str
        The document (from the on-disk cache when the deriving sources are unchanged).

    Raises
    ------
    ParameterError
        An unknown mode or format.
    """
    _check(mode, fmt)
    try:
        cached = _cache_file(mode, fmt)
        if cached.is_file():
            return cached.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        cached = None
    text = _render(mode, fmt)
    if cached is not None:
        try:
            from .._io import write_text_atomic

            cached.parent.mkdir(parents=True, exist_ok=True)
            write_text_atomic(cached, text, "equations cache")
        except (OSError, ValueError):  # a read-only home: no cache, no harm
            pass
    return text


def _render(mode: str, fmt: str) -> str:
    eq = mode_equations(mode)
    s = S.symbols()
    if fmt == "latex":
        names = {}
        for sym, tex in zip(s.q, (r"x", r"y", r"\theta", r"\gamma_1", r"d_1", r"\gamma_2",
                                  r"d_2"), strict=True):
            names[sym] = tex
        for sym, tex in zip(s.qd, (r"\dot x", r"\dot y", r"\dot\theta", r"\dot\gamma_1",
                                   r"\dot d_1", r"\dot\gamma_2", r"\dot d_2"), strict=True):
            names[sym] = tex
        for sym, tex in zip(s.xi, (r"\xi_x", r"\xi_y", r"\xi_\theta"), strict=True):
            names[sym] = tex
        names.update({s.params[0]: "M", s.params[1]: "I_c", s.params[2]: "I_p",
                      s.params[3]: "m", s.params[4]: "b"})

        def L(e):
            return sp.latex(e, symbol_names=names)

        def block(title, body):
            return f"% {title}\n\\begin{{equation}}\n{body}\n\\end{{equation}}\n"

        qd = sp.Matrix(s.qd)
        out = [f"% Reduced equations, mode: {mode} (blades down: "
               f"{', '.join(('left', 'right')[i] for i in S.MODE_BLADES[mode]) or 'none'})\n"]
        out.append(block("reduced Lagrangian", f"l = {L(eq.lagrangian)}"))
        for i in range(eq.constraints.rows):
            out.append(block(f"constraint one-form {i + 1}",
                             f"\\omega = {L((eq.constraints[i, :] * qd)[0])} = 0"))
        out.append(block("basis of S_q (body twists, columns)", f"Z = {L(eq.basis)}"))
        for j in range(eq.momenta.rows):
            out.append(block(f"generalised momentum p_{j + 1} (Eq. 10)",
                             f"p_{{{j + 1}}} = {L(eq.momenta[j])}"))
        out.append(block("connection (Eq. 13): S(r) xi = R(r) rdot + [0; p]",
                         f"S = {L(eq.system)},\\quad R = {L(eq.system_rhs)}"))
        out.append(block("determinant of S (zero only at singular configurations)",
                         f"\\det S = {L(eq.determinant)}"))
        out.append(block("body momentum", f"\\mu = {L(eq.body_momentum)}"))
        for j in range(eq.momentum_rate.rows):
            out.append(block("momentum equation (Eq. 11), with xi from the connection",
                             f"\\dot p_{{{j + 1}}} = {L(eq.momentum_rate[j])}"))
        return "\n".join(out)

    def fmt_expr(e):
        return sp.sstr(e)

    lines = [f"Reduced equations, mode {mode!r} (blades down: "
             f"{', '.join(('left', 'right')[i] for i in S.MODE_BLADES[mode]) or 'none'})",
             "body velocity xi = (xi_x, xi_y, xi_theta); shape r = (gamma1, d1, gamma2, d2)",
             "", "reduced Lagrangian:", f"  l = {fmt_expr(eq.lagrangian)}", ""]
    qd = sp.Matrix(s.qd)
    if eq.constraints.rows:
        lines.append("constraint one-forms (world frame):")
        for i in range(eq.constraints.rows):
            lines.append(f"  {fmt_expr((eq.constraints[i, :] * qd)[0])} = 0")
        lines.append("")
    lines.append(f"basis of S_q (k = {eq.basis.cols}), body twists (v_x, v_y, omega):")
    for j in range(eq.basis.cols):
        lines.append(f"  Z{j + 1} = {fmt_expr(list(eq.basis[:, j]))}")
    lines += ["", "generalised momenta (Eq. 10):"]
    for j in range(eq.momenta.rows):
        lines.append(f"  p{j + 1} = {fmt_expr(eq.momenta[j])}")
    lines += ["", "connection (Eq. 13): S(r) xi = R(r) rdot + [0; p], so "
              "xi = -A(r) rdot + I~^-1 p with -A = S^-1 R:"]
    for i in range(eq.system.rows):
        lines.append(f"  S[{i}] = {fmt_expr(list(eq.system[i, :]))}")
    for i in range(eq.system_rhs.rows):
        lines.append(f"  R[{i}] = {fmt_expr(list(eq.system_rhs[i, :]))}")
    lines.append(f"  det S = {fmt_expr(eq.determinant)}")
    lines += ["", "body momentum mu = dl/dxi:"]
    for i in range(3):
        lines.append(f"  mu_{'xy'[i] if i < 2 else 'theta'} = {fmt_expr(eq.body_momentum[i])}")
    lines += ["", "momentum equation (Eq. 11/14), dp_j/dt = mu . (dZ_j/dt + [xi, Z_j]),",
              "with xi given by the connection:"]
    for j in range(eq.momentum_rate.rows):
        lines.append(f"  dp{j + 1}/dt = {fmt_expr(eq.momentum_rate[j])}")
    lines += ["", "reconstruction: xdot = cos(theta) xi_x - sin(theta) xi_y, "
              "ydot = sin(theta) xi_x + cos(theta) xi_y, thetadot = xi_theta"]
    return "\n".join(lines)
