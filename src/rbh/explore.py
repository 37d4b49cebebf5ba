"""An interactive design page: ``rbh explore CONFIG --out FILE.html``.

A static, self-contained HTML file (inline script, no network): sliders for
the layer thickness, modulus, loss factor, area and the running speed; the
FRF, the transmissibility and the mode table are recomputed in the browser
on every move.  The page carries the model's data (M, the bearing's K_b and
C_b at the static operating point, the layer law and its parameters) and
evaluates the small problem itself:

* the layer by eq. 6, k_pu = G A / t with G = E / (2 (1 + nu)), and the
  configuration's damping law (``paper``: c = 2 eta k / omega_n,
  ``equivalent-viscous``: c = eta k / omega_n, ``hysteretic``: k (1 + i eta)),
  as :func:`layer_coefficients` does here — the Python reference the tests
  compare with rbh's own assembly;
* the modes as the roots of det(lambda^2 M + lambda C + K) = 0 (its
  coefficients from evaluations on a circle and a discrete Fourier
  transform, the roots by Aberth's iteration, per direction when x and y
  do not couple); a hysteretic layer enters at each mode's own frequency as
  the viscous Im K / omega_r, iterated as :func:`rbh.modal` does;
* the FRF by a complex solve of (K + i omega C - omega^2 M) at every point,
  the transmissibility as the layer force per unit input force.

Only the 4-DOF model on a ``shear-pad`` layer of a constant material has
these five parameters; other configurations are refused with a clear error.
"""

from __future__ import annotations

import html
import json
import math

import numpy as np

from .errors import InputError

__all__ = ["explore_data", "layer_coefficients", "render_page"]


def layer_coefficients(
    E: float, nu: float, eta: float, area: float, thickness: float, law: str, omega_n, m_i: float, m_o: float
) -> tuple[complex, float]:
    """(k, c) of the shear layer per direction: complex k (hysteretic) or real k with a dashpot c.

    ``omega_n`` is ``"outer"`` (sqrt(k / m_o)), ``"assembly"`` (sqrt(k / (m_i + m_o))) or a frequency in Hz.
    """
    k = E / (2.0 * (1.0 + nu)) * area / thickness
    if law == "hysteretic":
        return complex(k, eta * k), 0.0
    if omega_n == "outer":
        wn = math.sqrt(k / m_o)
    elif omega_n == "assembly":
        wn = math.sqrt(k / (m_i + m_o))
    else:
        wn = 2.0 * math.pi * float(omega_n)
    factor = {"paper": 2.0, "equivalent-viscous": 1.0}[law]
    return complex(k, 0.0), factor * eta * k / wn


def explore_data(machine, speed_rpm: float | None = None, margin: float = 0.15) -> dict:
    """Everything the page needs, in SI (JSON-able)."""
    system = machine.system()
    support = machine.support
    if machine.dofs != 4:
        raise InputError("model.dofs", machine.dofs, "4 (rbh explore evaluates the 4-DOF model in the browser)")
    d = support.describe(machine.masses) if hasattr(support, "describe") else {}
    if d.get("type") != "shear-pad":
        raise InputError(
            "support.type",
            d.get("type"),
            "'shear-pad' on a constant material (the sliders are eq. 6's t, E, eta and A)",
        )
    material = d.get("material", {})
    law = material.get("law")
    if law != "constant":
        # the type is right: what the page cannot carry is the material, so that is the field to name
        given = machine.raw.get("support", {}).get("material", material.get("name"))
        if isinstance(given, dict):  # an inline [support.material] table: its name, not its contents
            given = given.get("name", "[support.material]")
        raise InputError(
            "support.material",
            given,
            f"a constant material (inline E, nu, eta, or a material with law = 'constant'); this one's law is "
            f"{law!r}, whose modulus depends on frequency or temperature, and the sliders are eq. 6's single "
            "t, E, eta and A",
        )
    if tuple(system.dofs) != ("x_i", "y_i", "x_o", "y_o"):
        raise InputError("model.dofs", system.dofs, "the DOFs x_i, y_i, x_o, y_o")
    bearing = system.link("bearing")
    Kb = np.asarray(bearing.stiffness(0.0), complex).reshape(2, 2)
    Cb = np.asarray(bearing.damping(0.0), complex).reshape(2, 2)
    mat = d["material"]
    params = dict(
        E=float(mat["E_pa"]),
        nu=float(mat["nu"]),
        eta=float(mat["eta"]),
        area=float(d["area_m2"]),
        thickness=float(d["thickness_m"]),
        law=d["damping law"],
        omega_n=d.get("omega_n", "outer"),
    )
    if isinstance(params["omega_n"], str) and params["omega_n"].endswith(" Hz"):
        params["omega_n"] = float(params["omega_n"][:-3])
    m_i, m_o = float(machine.masses["i"]), float(machine.masses["o"])
    # the page must be rbh's model: its layer law against the assembled system, before anything is written
    k, c = layer_coefficients(m_i=m_i, m_o=m_o, **params)
    K_sys = np.asarray(system.K(0.0)).reshape(4, 4)
    C_sys = np.asarray(system.C(0.0)).reshape(4, 4)
    k_sys = K_sys[2, 2] - Kb[0, 0]
    c_sys = C_sys[2, 2] - Cb[0, 0]
    if not (abs(k_sys - k) <= 1e-9 * abs(k) and abs(c_sys - c) <= 1e-9 * max(abs(c), 1e-300) + 1e-12):
        raise InputError(
            "support", d.get("type"), f"a layer whose stiffness the page reproduces (got k = {k_sys} vs {k} N/m)"
        )
    s = machine.frf
    f_top = max(s.fmax, 1.0)
    speed = speed_rpm if speed_rpm is not None else min(1500.0, 60.0 * 0.5 * f_top)
    return {
        "name": machine.name,
        "dofs": list(system.dofs),
        "m_i": m_i,
        "m_o": m_o,
        "Kb": [[[v.real, v.imag] for v in row] for row in Kb],
        "Cb": [[v.real for v in row] for row in Cb],
        "layer": params,
        "fmin_hz": float(s.fmin),
        "fmax_hz": float(f_top),
        "input": s.input,
        "output": s.output,
        "speed_rpm": float(speed),
        "margin": float(margin),
        "ranges": {
            "thickness": [params["thickness"] / 4, params["thickness"] * 4],
            "E": [params["E"] / 5, params["E"] * 5],
            "eta": [0.0, max(1.0, 2 * params["eta"])],
            "area": [params["area"] / 4, params["area"] * 4],
            "speed_rpm": [0.0, 60.0 * f_top],
        },
    }


def render_page(data: dict) -> str:
    """The HTML page with ``data`` and the script inlined."""
    payload = json.dumps(data).replace("</", "<\\/")
    return (
        _PAGE.replace("@@TITLE@@", html.escape(data["name"]))
        .replace("@@DATA@@", payload)
        .replace("@@SCRIPT@@", _SCRIPT)
    )


_PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>rbh explore: @@TITLE@@</title>
<style>
body{font-family:system-ui,sans-serif;margin:1rem 2rem;color:#222}
.grid{display:grid;grid-template-columns:22rem 1fr;gap:1.5rem}
label{display:block;margin:.7rem 0 .1rem;font-size:.9rem}
input[type=range]{width:100%}
.val{font-weight:600;font-variant-numeric:tabular-nums}
table{border-collapse:collapse;font-size:.9rem;margin-top:.8rem}td,th{border:1px solid #ddd;padding:.2rem .5rem;
text-align:right}th{background:#f4f6f8}
canvas{border:1px solid #ddd;background:#fff;max-width:100%}
.ok{color:#070}.bad{color:#b00;font-weight:600}.small{font-size:.8rem;color:#555}
</style></head><body>
<h1>rbh explore: @@TITLE@@</h1>
<p class="small">Planar 4-DOF model (Makhmudova, Tursunov &amp; Avazova 2025, eqs. 1&ndash;6) evaluated in this
page: the layer k<sub>pu</sub> = G A / t (eq. 6), the modes from det(&lambda;<sup>2</sup>M + &lambda;C + K) = 0,
the FRF from (K + i&omega;C &minus; &omega;<sup>2</sup>M)<sup>&minus;1</sup>.  Works offline.</p>
<div class="grid"><div>
<label for="thickness">layer thickness t: <span class="val" id="thickness_val"></span> mm</label>
<input type="range" id="thickness">
<label for="E">modulus E: <span class="val" id="E_val"></span> MPa</label><input type="range" id="E">
<label for="eta">loss factor &eta;: <span class="val" id="eta_val"></span> (&ndash;)</label><input type="range" id="eta">
<label for="area">area A: <span class="val" id="area_val"></span> cm&sup2;</label><input type="range" id="area">
<label for="speed">running speed: <span class="val" id="speed_val"></span> rpm
 (<span id="speed_hz"></span> Hz)</label><input type="range" id="speed">
<p>first natural frequency f<sub>1</sub> = <span class="val" id="f1"></span> Hz</p>
<p>operating band (1&times; running speed &plusmn; <span id="margin_req"></span> %):
 <span id="band"></span> Hz<br>separation margin to the nearest mode: <span id="sep"></span></p>
<p class="small">layer: k<sub>pu</sub> = <span id="kpu"></span> N/m, c<sub>pu</sub> = <span id="cpu"></span> N&middot;s/m
 (damping law <span id="law"></span>)</p>
<table id="modes"><thead><tr><th>mode</th><th>f<sub>n</sub> [Hz]</th><th>f<sub>d</sub> [Hz]</th>
<th>&zeta; [&ndash;]</th><th>dir</th></tr></thead><tbody></tbody></table>
<p class="small">&zeta;: damping ratio; dir: the direction of the mode (x, y).</p>
</div><div>
<canvas id="frf" width="820" height="330"></canvas>
<canvas id="tr" width="820" height="330"></canvas>
<p class="small">Shaded: the operating band.  |T| = |F<sub>foundation</sub> / F<sub>input</sub>| (&ndash;).</p>
</div></div>
<script>
const DATA = @@DATA@@;
@@SCRIPT@@
</script></body></html>
"""

_SCRIPT = r"""
"use strict";
// ---- complex numbers as [re, im]
const cadd = (a, b) => [a[0] + b[0], a[1] + b[1]];
const csub = (a, b) => [a[0] - b[0], a[1] - b[1]];
const cmul = (a, b) => [a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0]];
const cdiv = (a, b) => { const d = b[0] * b[0] + b[1] * b[1]; return [(a[0] * b[0] + a[1] * b[1]) / d, (a[1] * b[0] - a[0] * b[1]) / d]; };
const cabs = a => Math.hypot(a[0], a[1]);

function det(A) {  // complex determinant by elimination with partial pivoting (A is copied)
  const n = A.length, a = A.map(r => r.map(v => [v[0], v[1]]));
  let d = [1, 0];
  for (let k = 0; k < n; k++) {
    let p = k;
    for (let i = k + 1; i < n; i++) if (cabs(a[i][k]) > cabs(a[p][k])) p = i;
    if (cabs(a[p][k]) === 0) return [0, 0];
    if (p !== k) { [a[p], a[k]] = [a[k], a[p]]; d = [-d[0], -d[1]]; }
    d = cmul(d, a[k][k]);
    for (let i = k + 1; i < n; i++) {
      const f = cdiv(a[i][k], a[k][k]);
      for (let j = k; j < n; j++) a[i][j] = csub(a[i][j], cmul(f, a[k][j]));
    }
  }
  return d;
}

function solve(A, b) {  // complex linear solve
  const n = A.length, a = A.map((r, i) => r.map(v => [v[0], v[1]]).concat([[b[i][0], b[i][1]]]));
  for (let k = 0; k < n; k++) {
    let p = k;
    for (let i = k + 1; i < n; i++) if (cabs(a[i][k]) > cabs(a[p][k])) p = i;
    [a[p], a[k]] = [a[k], a[p]];
    for (let i = k + 1; i < n; i++) {
      const f = cdiv(a[i][k], a[k][k]);
      for (let j = k; j <= n; j++) a[i][j] = csub(a[i][j], cmul(f, a[k][j]));
    }
  }
  const x = new Array(n);
  for (let i = n - 1; i >= 0; i--) {
    let s = a[i][n];
    for (let j = i + 1; j < n; j++) s = csub(s, cmul(a[i][j], x[j]));
    x[i] = cdiv(s, a[i][i]);
  }
  return x;
}

// ---- the model: M, C, K (complex K for a hysteretic layer) from the slider values
function layer(p) {
  const L = DATA.layer, k = p.E / (2 * (1 + L.nu)) * p.area / p.thickness;
  if (L.law === "hysteretic") return {k: [k, p.eta * k], c: 0};
  let wn;
  if (L.omega_n === "outer") wn = Math.sqrt(k / DATA.m_o);
  else if (L.omega_n === "assembly") wn = Math.sqrt(k / (DATA.m_i + DATA.m_o));
  else wn = 2 * Math.PI * L.omega_n;
  const factor = L.law === "paper" ? 2 : 1;
  return {k: [k, 0], c: factor * p.eta * k / wn};
}

function matrices(p) {
  const ly = layer(p), M = [], K = [], C = [];
  const m = [DATA.m_i, DATA.m_i, DATA.m_o, DATA.m_o];
  for (let i = 0; i < 4; i++) { M.push([0, 0, 0, 0]); K.push([[0, 0], [0, 0], [0, 0], [0, 0]]); C.push([0, 0, 0, 0]); M[i][i] = m[i]; }
  for (let a = 0; a < 2; a++) for (let b = 0; b < 2; b++) {  // bearing between node i (0,1) and node o (2,3)
    const kb = DATA.Kb[a][b], cb = DATA.Cb[a][b];
    K[a][b] = cadd(K[a][b], kb); K[a + 2][b + 2] = cadd(K[a + 2][b + 2], kb);
    K[a][b + 2] = csub(K[a][b + 2], kb); K[a + 2][b] = csub(K[a + 2][b], kb);
    C[a][b] += cb; C[a + 2][b + 2] += cb; C[a][b + 2] -= cb; C[a + 2][b] -= cb;
  }
  for (let d = 2; d < 4; d++) { K[d][d] = cadd(K[d][d], ly.k); C[d][d] += ly.c; }
  return {M, K, C, ly};
}

// ---- roots of det(l^2 M + l C + K) over a set of DOFs
function polyCoeffs(M, C, K, idx, r) {  // coefficients of q(z) = det(...) at l = r z, by a DFT of 2N samples
  const n = idx.length, deg = 2 * n, N = 2 * deg + 2, vals = [];
  for (let j = 0; j < N; j++) {
    const z = [Math.cos(2 * Math.PI * j / N), Math.sin(2 * Math.PI * j / N)], l = [r * z[0], r * z[1]], l2 = cmul(l, l);
    const A = idx.map(a => idx.map(b => cadd(cadd(cmul(l2, [M[a][b], 0]), cmul(l, [C[a][b], 0])), K[a][b])));
    vals.push(det(A));
  }
  const c = [];
  for (let k = 0; k <= deg; k++) {
    let s = [0, 0];
    for (let j = 0; j < N; j++) s = cadd(s, cmul(vals[j], [Math.cos(-2 * Math.PI * j * k / N), Math.sin(-2 * Math.PI * j * k / N)]));
    c.push([s[0] / N, s[1] / N]);
  }
  return c;  // c[k] multiplies z^k
}

function peval(c, z) {  // value and derivative (Horner)
  let p = [0, 0], dp = [0, 0];
  for (let k = c.length - 1; k >= 0; k--) { dp = cadd(cmul(dp, z), p); p = cadd(cmul(p, z), c[k]); }
  return [p, dp];
}

function aberth(c) {
  const deg = c.length - 1, z = [];
  for (let k = 0; k < deg; k++) z.push([Math.cos(2 * Math.PI * (k + 0.25) / deg) * 1.1, Math.sin(2 * Math.PI * (k + 0.25) / deg) * 1.1]);
  for (let it = 0; it < 500; it++) {
    let moved = 0;
    for (let k = 0; k < deg; k++) {
      const [p, dp] = peval(c, z[k]);
      if (cabs(p) === 0) continue;
      const ratio = cdiv(p, dp);
      let s = [0, 0];
      for (let j = 0; j < deg; j++) if (j !== k) s = cadd(s, cdiv([1, 0], csub(z[k], z[j])));
      const w = cdiv(ratio, csub([1, 0], cmul(ratio, s)));
      z[k] = csub(z[k], w);
      moved = Math.max(moved, cabs(w) / Math.max(cabs(z[k]), 1e-300));
    }
    if (moved < 1e-15) break;
  }
  for (let k = 0; k < deg; k++) for (let it = 0; it < 3; it++) {  // Newton polish
    const [p, dp] = peval(c, z[k]);
    if (cabs(dp) > 0) z[k] = csub(z[k], cdiv(p, dp));
  }
  return z;
}

function groups() {  // x and y separately when the bearing does not couple them
  const kb = DATA.Kb, cb = DATA.Cb;
  const cross = cabs(kb[0][1]) + cabs(kb[1][0]) + Math.abs(cb[0][1]) + Math.abs(cb[1][0]);
  return cross === 0 ? [[[0, 2], "x"], [[1, 3], "y"]] : [[[0, 1, 2, 3], "xy"]];
}

function eigen(M, C, K, idx) {
  let tk = 0, tm = 0;
  for (const a of idx) { tk += cabs(K[a][a]); tm += M[a][a]; }
  const r = Math.sqrt(tk / tm);  // |lambda| scale: the roots of q(z) = p(r z) lie near the unit circle
  return aberth(polyCoeffs(M, C, K, idx, r)).map(z => [z[0] * r, z[1] * r]);
}

function modes(p) {
  const {M, K, C} = matrices(p), out = [];
  const hyst = K.some(row => row.some(v => v[1] !== 0));
  const Kr = K.map(row => row.map(v => [v[0], 0]));
  for (const [idx, dir] of groups()) {
    if (!hyst) {
      for (const l of eigen(M, C, K, idx)) if (l[1] > 1e-9 * cabs(l)) out.push({l, dir});
      continue;
    }
    // hysteretic: each mode at its own frequency, the loss part Im K / w_r as a dashpot (as rbh.modal)
    const start = eigen(M, C, Kr, idx).filter(l => l[1] > 1e-9 * cabs(l));
    for (let l of start) {
      for (let it = 0; it < 100; it++) {
        const w = cabs(l), Ce = C.map((row, a) => row.map((v, b) => v + K[a][b][1] / w));
        const cand = eigen(M, Ce, Kr, idx).filter(z => z[1] > 0);
        let best = cand[0];
        for (const z of cand) if (cabs(csub(z, l)) < cabs(csub(best, l))) best = z;
        const done = Math.abs(cabs(best) - w) < 1e-12 * w;
        l = best;
        if (done) break;
      }
      out.push({l, dir});
    }
  }
  return out.map(m => ({f_n: cabs(m.l) / (2 * Math.PI), f_d: m.l[1] / (2 * Math.PI), zeta: -m.l[0] / cabs(m.l), dir: m.dir}))
            .sort((a, b) => a.f_n - b.f_n || a.dir.localeCompare(b.dir));
}

function responses(p, f) {
  const {M, K, C, ly} = matrices(p), dofs = DATA.dofs, i = dofs.indexOf(DATA.input), o = dofs.indexOf(DATA.output);
  const dirOut = DATA.input.startsWith("x") ? 2 : 3;
  const H = [], T = [];
  for (const fh of f) {
    const w = 2 * Math.PI * fh;
    const D = M.map((row, a) => row.map((m, b) => [K[a][b][0] - w * w * m, K[a][b][1] + w * C[a][b]]));
    const rhs = [0, 1, 2, 3].map(a => [a === i ? 1 : 0, 0]);
    const x = solve(D, rhs);
    H.push(cabs(x[o]));
    T.push(cabs(cmul(cadd(ly.k, [0, w * ly.c]), x[dirOut])));
  }
  return {H, T};
}

// ---- plotting on a canvas: linear x, log y
function plot(canvas, f, y, opts) {
  const g = canvas.getContext("2d"), W = canvas.width, Hh = canvas.height, L = 92, R = 16, Tp = 26, B = 44;
  g.clearRect(0, 0, W, Hh); g.font = "12px sans-serif"; g.fillStyle = "#222";
  const ymin0 = Math.min(...y.filter(v => v > 0)), ymax0 = Math.max(...y);
  const lo = Math.floor(Math.log10(ymin0)), hi = Math.ceil(Math.log10(ymax0));
  const X = v => L + (v - f[0]) / (f[f.length - 1] - f[0]) * (W - L - R);
  const Y = v => Tp + (hi - Math.log10(v)) / Math.max(hi - lo, 1) * (Hh - Tp - B);
  const [b0, b1] = opts.band;  // operating band
  g.fillStyle = "rgba(255,140,0,0.18)"; g.fillRect(X(Math.max(b0, f[0])), Tp, Math.max(0, X(Math.min(b1, f[f.length - 1])) - X(Math.max(b0, f[0]))), Hh - Tp - B);
  g.strokeStyle = "#ccc"; g.fillStyle = "#222"; g.lineWidth = 1;
  for (let e = lo; e <= hi; e++) {
    g.beginPath(); g.moveTo(L, Y(10 ** e)); g.lineTo(W - R, Y(10 ** e)); g.stroke();
    g.fillText("1e" + e, L - 40, Y(10 ** e) + 4);
  }
  const span = f[f.length - 1] - f[0], step = [1, 2, 5, 10, 20, 25, 50, 100, 200, 500, 1000].find(s => span / s <= 10);
  for (let v = Math.ceil(f[0] / step) * step; v <= f[f.length - 1]; v += step) {
    g.beginPath(); g.moveTo(X(v), Tp); g.lineTo(X(v), Hh - B); g.stroke(); g.fillText(String(v), X(v) - 8, Hh - B + 16);
  }
  g.strokeStyle = "#1f77b4"; g.lineWidth = 1.8; g.beginPath();
  y.forEach((v, k) => { const yy = Y(Math.max(v, 10 ** lo)); k ? g.lineTo(X(f[k]), yy) : g.moveTo(X(f[k]), yy); });
  g.stroke();
  g.fillStyle = "#222"; g.fillText(opts.xlabel, W / 2 - 40, Hh - 8); g.fillText(opts.title, L, 16);
  g.save(); g.translate(14, Tp + (Hh - Tp - B) / 2 + 60); g.rotate(-Math.PI / 2); g.fillText(opts.ylabel, 0, 0); g.restore();
}

// ---- the controls
const R = DATA.ranges, S = {};
const sliders = {
  thickness: {min: R.thickness[0], max: R.thickness[1], scale: 1e3, digits: 2, value: DATA.layer.thickness, step: 0.01},
  E: {min: R.E[0], max: R.E[1], scale: 1e-6, digits: 1, value: DATA.layer.E, step: 0.1},
  eta: {min: R.eta[0], max: R.eta[1], scale: 1, digits: 3, value: DATA.layer.eta, step: 0.001},
  area: {min: R.area[0], max: R.area[1], scale: 1e4, digits: 2, value: DATA.layer.area, step: 0.01},
  speed: {min: R.speed_rpm[0], max: R.speed_rpm[1], scale: 1, digits: 0, value: DATA.speed_rpm, step: 10},
};
function params() {  // SI values of the sliders
  const v = k => Number(document.getElementById(k).value) / sliders[k].scale;
  return {thickness: v("thickness"), E: v("E"), eta: v("eta"), area: v("area"), speed_rpm: v("speed")};
}
function update() {
  const p = params();
  for (const k in sliders) document.getElementById(k + "_val").textContent = Number(document.getElementById(k).value).toFixed(sliders[k].digits);
  const ms = modes(p), f_run = p.speed_rpm / 60, m = DATA.margin;
  document.getElementById("speed_hz").textContent = f_run.toFixed(2);
  const f1 = document.getElementById("f1");
  f1.textContent = ms.length ? ms[0].f_n.toFixed(4) : "none"; f1.dataset.value = ms.length ? String(ms[0].f_n) : "";
  const body = document.querySelector("#modes tbody"); body.innerHTML = "";
  ms.forEach((mo, j) => {
    const tr = document.createElement("tr");
    tr.innerHTML = `<td>${j + 1}</td><td data-value="${mo.f_n}">${mo.f_n.toFixed(4)}</td><td>${mo.f_d.toFixed(4)}</td><td>${mo.zeta.toFixed(5)}</td><td>${mo.dir}</td>`;
    body.appendChild(tr);
  });
  document.getElementById("margin_req").textContent = (100 * m).toFixed(0);
  document.getElementById("band").textContent = `${(f_run * (1 - m)).toFixed(2)} – ${(f_run * (1 + m)).toFixed(2)}`;
  let sep = Infinity;
  for (const mo of ms) sep = Math.min(sep, Math.abs(mo.f_n - f_run) / f_run);  // as rbh speed: relative to the excitation
  const el = document.getElementById("sep");
  el.textContent = isFinite(sep) ? `${(100 * sep).toFixed(1)} % ${sep >= m ? "(clear)" : "(TOO CLOSE: below " + (100 * m).toFixed(0) + " %)"}` : "no mode";
  el.className = sep >= m ? "ok" : "bad";
  const ly = layer(p);
  document.getElementById("kpu").textContent = ly.k[0].toExponential(4);
  document.getElementById("cpu").textContent = ly.c.toExponential(4);
  document.getElementById("law").textContent = DATA.layer.law;
  const n = 801, f = [];
  for (let k = 0; k < n; k++) f.push(DATA.fmin_hz + (DATA.fmax_hz - DATA.fmin_hz) * k / (n - 1));
  const {H, T} = responses(p, f), band = [f_run * (1 - m), f_run * (1 + m)];
  plot(document.getElementById("frf"), f, H, {band, xlabel: "frequency [Hz]", ylabel: `|${DATA.output} / F ${DATA.input}| [m/N]`,
       title: `receptance ${DATA.output} / F at ${DATA.input}`});
  plot(document.getElementById("tr"), f, T, {band, xlabel: "frequency [Hz]", ylabel: "|T| [–]",
       title: `force transmissibility to the foundation (${DATA.input.slice(0, 1)})`});
  document.body.dataset.updates = String(Number(document.body.dataset.updates || 0) + 1);
}
for (const k in sliders) {
  const s = sliders[k], el = document.getElementById(k);
  el.min = s.min * s.scale; el.max = s.max * s.scale; el.step = s.step; el.value = (s.value * s.scale).toFixed(s.digits);
  el.addEventListener("input", update);
}
update();
"""
