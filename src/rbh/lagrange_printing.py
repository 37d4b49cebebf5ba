"""Printing the derived equations of motion: plain text, LaTeX and Markdown.

:mod:`rbh.lagrange` derives the equations (energies, Lagrange's equations,
M, C, K, F); this module writes an :class:`~rbh.lagrange.Equations` as a
document — ``Equations.to_text()``, ``to_latex()`` and ``to_markdown()`` call
:func:`_render` with a text or a LaTeX style — and prints single
expressions (:func:`latex`, :func:`text`).
"""

from __future__ import annotations

import re

import sympy as sp
from sympy.physics.vector.printing import VectorLatexPrinter, VectorStrPrinter

__all__ = ["latex", "text"]


def _fmt_float(v: float) -> str:
    return f"{v:.6g}"


class _Text(VectorStrPrinter):
    def _print_Float(self, expr):
        return _fmt_float(float(expr))


def _latex_name(name: str) -> str:
    """LaTeX for the names rbh uses: m_i -> m_{i}, k_bx -> k_{b,x}, f_x_i -> f_{x_i}."""
    m = re.fullmatch(r"([kc])_([A-Za-z0-9]+?)(xy|yx|x|y)", name)
    if m:
        return f"{m.group(1)}_{{{m.group(2)},{m.group(3)}}}"
    m = re.fullmatch(r"f_([xy])_(\w+)", name)
    if m:
        return f"f_{{{m.group(1)}_{{{m.group(2)}}}}}"
    m = re.fullmatch(r"Qs_([xy])_(\w+)", name)
    if m:
        return f"Q^{{s}}_{{{m.group(1)}_{{{m.group(2)}}}}}"
    m = re.fullmatch(r"([A-Za-z]+)_(\w+)", name)
    if m:
        return f"{m.group(1)}_{{{m.group(2)}}}"
    return {"alpha": r"\alpha", "theta": r"\theta", "psi": r"\psi", "rho": r"\rho"}.get(name, name)


class _Latex(VectorLatexPrinter):
    def _print_Symbol(self, expr, style="plain"):
        return _latex_name(expr.name)

    def _print_Float(self, expr):
        s = _fmt_float(float(expr))
        if "e" in s:
            mant, exp = s.split("e")
            return rf"{mant} \cdot 10^{{{int(exp)}}}"
        return s


def latex(expr) -> str:
    """LaTeX of an expression with rbh's names (k_{b,x}, dotted time derivatives)."""
    return _Latex().doprint(expr)


def text(expr) -> str:
    """Plain text of an expression (derivatives as x_i', x_i'')."""
    return _Text().doprint(expr)


class _TextStyle:
    """Plain-text pieces of the printed derivation."""

    markdown = False

    def expr(self, e) -> str:
        return _Text().doprint(e)

    def dof(self, name: str) -> str:
        return name

    def matrix(self, name, mat, dofs) -> list[str]:
        lines = [f"{name} ="]
        if len(dofs) <= 4:
            w = [max(len(self.expr(mat[i, j])) for i in range(mat.rows)) for j in range(mat.cols)]
            for i in range(mat.rows):
                lines.append("  [ " + "  ".join(self.expr(mat[i, j]).rjust(w[j]) for j in range(mat.cols)) + " ]")
        else:
            for i in range(mat.rows):
                for j in range(mat.cols):
                    if mat[i, j] != 0:
                        lines.append(f"  {name}[{dofs[i]}, {dofs[j]}] = {self.expr(mat[i, j])}")
            lines.append("  (other entries 0)")
        return lines

    def vector(self, name, vec, dofs) -> list[str]:
        return [f"{name} ="] + [f"  {d}: {self.expr(v)}" for d, v in zip(dofs, vec, strict=True)]


class _LatexStyle:
    """LaTeX pieces of the printed derivation (a LaTeX fragment, or Markdown with $$ maths)."""

    def __init__(self, markdown: bool):
        self.markdown = markdown

    def expr(self, e) -> str:
        return _Latex().doprint(e)

    def dof(self, name: str) -> str:
        return _latex_name(name)

    def math(self, body: list[str]) -> list[str]:
        if self.markdown:
            return ["$$", r"\begin{aligned}"] + body + [r"\end{aligned}", "$$"]
        return [r"\begin{align*}"] + body + [r"\end{align*}"]

    def matrix_tex(self, mat) -> str:
        rows = [" & ".join(self.expr(mat[i, j]) for j in range(mat.cols)) for i in range(mat.rows)]
        return r"\begin{bmatrix}" + r" \\ ".join(rows) + r"\end{bmatrix}"


def _describe_delta(ls, fixed) -> tuple[str, str]:
    def node(n):
        return None if (n is None or n in fixed) else n

    a, b = node(ls.a), node(ls.b)
    return a, b


def _render(eq, s) -> str:
    """The document of ``eq`` (an :class:`rbh.lagrange.Equations`) in style ``s``."""
    is_tex = isinstance(s, _LatexStyle)
    out: list[str] = []
    dofs = eq.dofs
    n = len(dofs)
    title = eq.title or "model"
    kind = "with the configuration's numbers" if eq.numeric else "symbolic"
    if is_tex:
        out += (
            [f"### Equations of motion: {title} ({kind})", ""]
            if s.markdown
            else [rf"\subsection*{{Equations of motion: {_tex_text(title)} ({kind})}}", ""]
        )
    else:
        head = f"Equations of motion: {title} ({kind})"
        out += [head, "=" * len(head), ""]

    # eq. (1)
    qs = ", ".join(s.dof(d) for d in dofs)
    fixed_txt = ""
    if eq.fixed:
        fixed_txt = (
            f"Fixed to the foundation: node(s) {', '.join(eq.fixed)} (their displacements are 0; "
            "links to them act on the foundation)."
        )
    if is_tex:
        out += [f"Generalized coordinates (eq. 1), {n} DOFs:", ""]
        out += s.math([rf"q &= \left[{qs}\right]^T"])
        if fixed_txt:
            out += ["", fixed_txt]
        out += [
            "",
            "Links (relative displacement $\\Delta = q_a - q_b$; the foundation and fixed nodes have $q = 0$):",
            "",
        ]
        body = []
        for ls in eq.links:
            a, b = _describe_delta(ls, eq.fixed)
            da = f"q_{{{a}}}" if a else "0"
            db = f" - q_{{{b}}}" if b else ""
            dash = "–" if s.markdown else "--"
            where = f"{ls.a}{dash}{ls.b if ls.b is not None else 'foundation'}"
            body.append(
                rf"{_latex_name(ls.K_name)} &= {s.matrix_tex(ls.K)}, \quad "
                rf"{_latex_name(ls.C_name)} = {s.matrix_tex(ls.C)}, \quad "
                rf"\Delta_{{{ls.K_name[2:]}}} = {da}{db} \quad \text{{({ls.name}, {where})}} \\"
            )
        body[-1] = body[-1].rstrip(" \\")
        out += s.math(body)
    else:
        out += [f"Generalized coordinates (eq. 1), {n} DOFs: q = [{qs}]^T"]
        if fixed_txt:
            out.append(fixed_txt)
        out += ["", "Links (Delta = q_a - q_b; the foundation and fixed nodes have q = 0):"]
        for ls in eq.links:
            a, b = _describe_delta(ls, eq.fixed)
            delta = (f"q_{a}" if a else "0") + (f" - q_{b}" if b else "")
            where = f"{ls.a}-{ls.b if ls.b is not None else 'foundation'}"
            out.append(f"  {ls.name} ({where}): Delta_{ls.K_name[2:]} = {delta}")
            out.append(f"    {ls.K_name} = {_text_matrix(s, ls.K)}    {ls.C_name} = {_text_matrix(s, ls.C)}")
    out.append("")

    # eqs. (2)-(4), generalized forces
    sections = [
        ("Kinetic energy (eq. 2)", "T", eq.T),
        ("Potential energy (eq. 3)", r"\Pi" if is_tex else "Pi", eq.Pi),
        ("Rayleigh dissipation function (eq. 4)", "R", eq.R),
    ]
    for label, sym, e in sections:
        if is_tex:
            out += [f"{label}:", ""] + s.math([rf"{sym} &= {s.expr(e)}"]) + [""]
        else:
            out += [f"{label}:", f"  {sym} = {s.expr(e)}", ""]
    if eq.notes:
        out += [note for note in eq.notes] + [""]

    # eq. (5)
    if is_tex:
        out += [
            r"Lagrange's equations (eq. 5), $\frac{d}{dt}\frac{\partial T}{\partial \dot q_k} - "
            r"\frac{\partial T}{\partial q_k} + \frac{\partial R}{\partial \dot q_k} + "
            rf"\frac{{\partial \Pi}}{{\partial q_k}} = Q_k$, $k = 1 \dots {n}$:",
            "",
        ]
        body = []
        for d, (inertia, dissip, elastic, Qk) in zip(dofs, eq.terms, strict=True):
            lhs = _join([s.expr(inertia), s.expr(dissip), s.expr(elastic)])
            body.append(rf"[{s.dof(d)}]\quad {lhs} &= {s.expr(Qk)} \\")
        body[-1] = body[-1].rstrip(" \\")
        out += s.math(body)
    else:
        out += [f"Lagrange's equations (eq. 5), d/dt(dT/dq_k') - dT/dq_k + dR/dq_k' + dPi/dq_k = Q_k, k = 1..{n}:"]
        w = max(len(d) for d in dofs) + 2
        for d, (inertia, dissip, elastic, Qk) in zip(dofs, eq.terms, strict=True):
            lhs = _join([s.expr(inertia), s.expr(dissip), s.expr(elastic)])
            out.append(f"  {('[' + d + ']').ljust(w)} {lhs} = {s.expr(Qk)}")
    out.append("")

    # matrix form
    if is_tex:
        out += [r"Matrix form $M \ddot q + C \dot q + K q = F$ (the coefficients of $\ddot q$, $\dot q$, $q$):", ""]
        for name, mat in (("M", eq.M), ("C", eq.C), ("K", eq.K)):
            out += s.math([rf"{name} &= {s.matrix_tex(mat)}"])
        out += s.math([rf"F &= {s.matrix_tex(eq.F)}"])
    else:
        out += ["Matrix form M q'' + C q' + K q = F (rows and columns in the order of q):"]
        for name, mat in (("M", eq.M), ("C", eq.C), ("K", eq.K)):
            out += ["  " + line for line in s.matrix(name, mat, dofs)]
        out += ["  " + line for line in s.vector("F", eq.F, dofs)]
    out.append("")

    # parameters
    if is_tex:
        out += ["Parameters:", ""]
        rows = []
        for sym in eq.symbols:
            desc, unit, *val = eq.parameters[sym]
            v = f" = {_fmt_value(val[0])} {unit}" if val and val[0] is not None else f", {unit}"
            rows.append(f"- ${_latex_name(sym.name)}$: {desc}{v}")
        out += rows
        out += [f"- ${_latex_name('f_' + d)}(t)$: excitation force on {d}, N" for d in dofs[:1]]
        if n > 1:
            out[-1] += " (likewise for every coordinate)"
    else:
        out += ["Parameters:"]
        for sym in eq.symbols:
            desc, unit, *val = eq.parameters[sym]
            v = f" = {_fmt_value(val[0])} {unit}" if val and val[0] is not None else f" [{unit}]"
            out.append(f"  {sym.name}: {desc}{v}")
        out.append("  f_<dof>(t): excitation force on that coordinate [N]")
    return "\n".join(out).rstrip() + "\n"


def _fmt_value(v) -> str:
    if isinstance(v, sp.Basic):
        v = complex(v) if not v.is_real else float(v)
    if isinstance(v, complex):
        return f"{_fmt_float(v.real)}{'+' if v.imag >= 0 else '-'}{_fmt_float(abs(v.imag))}i"
    return _fmt_float(float(v))


def _join(parts: list[str]) -> str:
    """Join printed terms with + (or - when a term is printed with a leading minus)."""
    out = ""
    for p in (p for p in parts if p != "0"):
        if not out:
            out = p
        elif p.startswith("-"):
            out += " - " + p[1:].lstrip()
        else:
            out += " + " + p
    return out or "0"


def _text_matrix(s, mat) -> str:
    return (
        "[["
        + ", ".join(s.expr(mat[0, j]) for j in range(2))
        + "], ["
        + ", ".join(s.expr(mat[1, j]) for j in range(2))
        + "]]"
    )


def _tex_text(text: str) -> str:
    return re.sub(r"([&%$#_{}])", r"\\\1", text)
