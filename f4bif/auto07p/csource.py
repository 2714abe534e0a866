"""C source of the aircraft for AUTO-07p: the tables' piecewise-polynomial coefficients written out, and f(x, u) as in `f4bif.model`."""

from __future__ import annotations

import numpy as np

from f4bif import units
from f4bif.model.equations import CONTROL_NAMES, STATE_NAMES
from f4bif.model.tables import COEFFICIENTS

# AUTO parameters besides the five controls (PAR(1..5)): values f4bif writes in PVLS for output.
PAR_ALPHA_DEG = 6        # alpha (deg) of the solution (of its first mesh point for cycles)
PAR_CONTROL_DEG = 7      # the free control as applied (scale * PAR(free)), display units


def _num(v: float) -> str:
    r = repr(float(v))
    return r if ("e" in r or "." in r or "inf" in r or "nan" in r) else r + ".0"


def _array(name: str, a: np.ndarray) -> str:
    """A C `static const double` array with every value exact to the last bit."""
    a = np.asarray(a, dtype=float)
    dims = "".join(f"[{d}]" for d in a.shape)
    flat = [_num(v) for v in a.ravel()]
    rows = [", ".join(flat[i:i + 4]) for i in range(0, len(flat), 4)]
    return f"static const double {name}{dims} = {{\n  " + ",\n  ".join(rows) + "\n};\n"


# The model code is written over a scalar type F4R (double here) and its functions.
REAL_MACROS = """#define F4R double
#define F4RE(z) (z)
#define F4SIN sin
#define F4COS cos
#define F4TAN tan
"""
_HELPERS = r"""
static int f4_locate(const double *x, int m, double t)
{
  /* interval i with x[i] <= t < x[i+1], clamped to 0 .. m-2 (outside the table: end polynomial) */
  int lo = 0, hi = m - 1;
  if (!(t > x[0])) return 0;
  if (t >= x[m - 1]) return m - 2;
  while (hi - lo > 1) {
    int mid = (lo + hi) / 2;
    if (x[mid] <= t) lo = mid; else hi = mid;
  }
  return lo;
}
"""


def _group_code(k: int, alpha: np.ndarray, c: np.ndarray, names: list[str]) -> tuple[str, str]:
    """Arrays and evaluation code of one group of 1-D tables sharing an alpha grid."""
    K, m1, nt = c.shape
    data = _array(f"G{k}_X", alpha) + _array(f"G{k}_C", np.transpose(c, (1, 0, 2)))   # [interval][power][table]
    idx = [COEFFICIENTS.index(n) for n in names]
    lines = [f"  {{ /* {', '.join(names)} */",
             f"    int i = f4_locate(G{k}_X, {alpha.size}, F4RE(alpha));",
             f"    F4R d = alpha - G{k}_X[i];",
             f"    int j;",
             f"    for (j = 0; j < {nt}; j++) {{",
             f"      F4R v = G{k}_C[i][0][j];",
             f"      int kk;",
             f"      for (kk = 1; kk < {K}; kk++) v = v * d + G{k}_C[i][kk][j];",
             f"      tab[G{k}_IDX[j]] = v;",
             "    }",
             "  }"]
    data += f"static const int G{k}_IDX[{nt}] = {{{', '.join(map(str, idx))}}};\n"
    return data, "\n".join(lines) + "\n"


# the C name of each second variable of a 2-D table in `f4_rhs`
_C_VARIABLE = {"beta": "beta", "delta_stab": "ds", "phat": "phat", "rhat": "rhat"}


def _table_2d_code(name: str, var: str, interp, target: str | None = None) -> tuple[str, str]:
    """Arrays and evaluation code of one 2-D table in (alpha, var): stored into its coefficient's slot, or,
    an increment table (`target` its coefficient), added to it."""
    c = np.asarray(interp.c)                      # (Ks, ms, Kt, mt)
    Ks, ms, Kt, mt = c.shape
    P = f"T2_{name}" if target is None else f"T2I_{name.replace('.', '_')}"
    slot = f"tab[{COEFFICIENTS.index(name if target is None else target)}]"
    store = f"{slot} = v;" if target is None else f"{slot} = {slot} + v;"
    data = (_array(f"{P}_XA", interp.xs) + _array(f"{P}_XB", interp.xt)
            + _array(f"{P}_C", np.transpose(c, (1, 3, 0, 2))))                   # [ia][ib][ks][kt]
    s = _C_VARIABLE[var]
    what = "" if target is None else f", added to {target}"
    code = f"""  {{ /* {name}(alpha, {var}): piecewise polynomial in both variables{what} */
    int i = f4_locate({P}_XA, {interp.xs.size}, F4RE(alpha)), j = f4_locate({P}_XB, {interp.xt.size}, F4RE({s}));
    F4R da = alpha - {P}_XA[i], db = {s} - {P}_XB[j], acc[{Kt}], v;
    int ks, kt;
    for (kt = 0; kt < {Kt}; kt++) {{
      acc[kt] = {P}_C[i][j][0][kt];
      for (ks = 1; ks < {Ks}; ks++) acc[kt] = acc[kt] * da + {P}_C[i][j][ks][kt];
    }}
    v = acc[0];
    for (kt = 1; kt < {Kt}; kt++) v = v * db + acc[kt];
    {store}
  }}
"""
    return data, code


def _schedule_code(j: int, sch, state_names) -> tuple[str, str]:
    """Arrays and code applying one control schedule to the parameter copy `pp` (as `Schedule.apply`)."""
    if sch.state not in state_names:
        raise ValueError(f"schedule {sch.control}({sch.state}): {sch.state} is not a state of this model order "
                         f"({', '.join(state_names)})")
    if sch.control not in CONTROL_NAMES:
        raise ValueError(f"schedule control {sch.control!r} is not one of {CONTROL_NAMES}")
    ip = sch._interp
    c = np.asarray(ip.c)                                       # (K, m-1)
    K = c.shape[0]
    i = list(state_names).index(sch.state)
    k = CONTROL_NAMES.index(sch.control)
    data = _array(f"S{j}_X", ip.x) + _array(f"S{j}_C", c.T)    # [interval][power]
    blend = float(sch.blend)
    code = f"""  {{ /* schedule {sch.control}({sch.state}), {sch.kind}: from {_num(sch.start)} (rad), held beyond {_num(sch.end)} */
    const F4R xi = x[{i}];
    if (F4RE(xi) >= {_num(sch.start)}) {{
      F4R sv;
      if (F4RE(xi) > {_num(sch.end)}) sv = {_num(sch.values[-1])};
      else {{
        int ii = f4_locate(S{j}_X, {ip.x.size}, F4RE(xi)), kk;
        F4R d = xi - S{j}_X[ii];
        sv = S{j}_C[ii][0];
        for (kk = 1; kk < {K}; kk++) sv = sv * d + S{j}_C[ii][kk];
      }}
      if ({_num(blend)} > 0.0 && F4RE(xi) < {_num(sch.start + blend)}) {{
        F4R t = (xi - {_num(sch.start)}) / {_num(blend if blend > 0 else 1.0)}, w = t * t * (3.0 - 2.0 * t);
        pp[{k}] = pp[{k}] + w * (sv - pp[{k}]);
      }} else pp[{k}] = sv;
    }}
  }}
"""
    return data, code


def rhs_source(aircraft, free_index: int, scale: float, schedules=()) -> str:
    """C function `f4_rhs(x, par, f)`: the model's f with u = par * (scale at free_index), the controls
    of `schedules` (`f4bif.tailoring.Schedule`, applied in order as `scheduled_system` does) replaced."""
    ac = aircraft
    P = ac.params
    aero = ac.aero
    data, evals = [], []
    for k, g in enumerate(aero.groups):
        d, e = _group_code(k, np.asarray(g.alpha), np.asarray(g.c), list(g.names))
        data.append(d)
        evals.append(e)
    two_d = [_table_2d_code(n, var, ip) for n, (var, ip) in aero.interpolants_2d.items()]
    two_d += [_table_2d_code(n, var, ip, coef) for n, (coef, var, ip) in aero.increments.items()]
    d2 = "".join(d for d, _ in two_d)
    e2 = "".join(e for _, e in two_d)
    sched = [_schedule_code(j, sc, ac.state_names) for j, sc in enumerate(schedules)]
    d2 += "".join(d for d, _ in sched)
    sched_code = "".join(c for _, c in sched)
    T = {n: f"tab[{COEFFICIENTS.index(n)}]" for n in COEFFICIENTS}
    names = ac.state_names
    held = ac.fixed_states
    get = []
    for s in STATE_NAMES:
        if s in held:
            get.append(f"  const F4R {s} = {_num(held[s])};   /* held at order {ac.order} */")
        else:
            get.append(f"  const F4R {s} = x[{names.index(s)}];")
    sas = ac.sas if ac.order == 10 else None
    rudder = "x[9]" if sas is not None else "u[2]"
    outs = {"p": "p_dot", "q": "q_dot", "r": "r_dot", "alpha": "alpha_dot", "beta": "beta_dot",
            "V": "v_dot", "phi": "phi_dot", "theta": "theta_dot"}
    store = [f"  f[{i}] = {outs[s]};" for i, s in enumerate(names) if s in outs]
    if sas is not None:
        store += [f"  f[8] = (r - x[8]) / {_num(sas.washout_tau)};",
                  f"  f[9] = (u[2] + {_num(sas.yaw_rate_gain)} * (r - x[8]) - x[9]) / {_num(sas.actuator_tau)};"]
    mult = [1.0] * 5
    mult[free_index] = float(scale)
    src = f"""
/* ---- aerodynamic tables: {aero.kind} interpolation, coefficients of f4bif.model.interp written out ---- */
{''.join(data)}{d2}{_HELPERS}
static const double F4_MULT[5] = {{{', '.join(_num(v) for v in mult)}}};

void f4_rhs(const F4R *x, const F4R *par, F4R *f)
{{
  F4R u[5], pp[5], tab[{len(COEFFICIENTS)}];
  int k;
{chr(10).join(get)}
  for (k = 0; k < 5; k++) pp[k] = par[k];
{sched_code}  for (k = 0; k < 5; k++) u[k] = pp[k] * F4_MULT[k];
  {{
  const F4R ds = u[0], da = u[1], dr = {rudder}, thrust = u[3], dtv = u[4];
  const double mass = {_num(P.mass)}, Ixx = {_num(P.Ixx)}, Iyy = {_num(P.Iyy)}, Izz = {_num(P.Izz)};
  const double Ixz = {_num(P.Ixz)}, S = {_num(P.S)}, b = {_num(P.b)}, c = {_num(P.c)};
  const double rho = {_num(P.rho)}, g = {_num(P.g)}, nx = {_num(P.nozzle_x)}, nz = {_num(P.nozzle_z)};
  F4R qbar_s, two_v, phat, qhat, rhat, CL, CD, CY, Cl, Cm_static, Cn, sa, ca, sb, cb, fx, fy, fz;
  F4R xw, yw, zw, alpha_dot, cm, thrust_moment, L, M, N, a_rhs, n_rhs, det;
  F4R p_dot, q_dot, r_dot, beta_dot, v_dot, phi_dot, theta_dot;
{''.join(evals)}
  qbar_s = 0.5 * rho * V * V * S;
  two_v = 2.0 * V;
  phat = p * b / two_v; qhat = q * c / two_v; rhat = r * b / two_v;
{e2}  CL = {T['CL_0']} + {T['CL_de']} * ds + {T['CL_q']} * qhat;
  CD = {T['CD_0']} + {T['CD_de']} * ds;
  CY = {T['CY_beta']} * beta + {T['CY_da']} * da + {T['CY_dr']} * dr + {T['CY_p']} * phat + {T['CY_r']} * rhat;
  Cl = {T['Cl_beta']} * beta + {T['Cl_da']} * da + {T['Cl_dr']} * dr + {T['Cl_p']} * phat + {T['Cl_r']} * rhat;
  Cm_static = {T['Cm_0']} + {T['Cm_de']} * ds + {T['Cm_q']} * qhat;
  Cn = {T['Cn_beta']} * beta + {T['Cn_da']} * da + {T['Cn_dr']} * dr + {T['Cn_p']} * phat + {T['Cn_r']} * rhat;
  sa = F4SIN(alpha); ca = F4COS(alpha); sb = F4SIN(beta); cb = F4COS(beta);
  fx = -mass * g * F4SIN(theta) + thrust * F4COS(dtv);
  fy = mass * g * F4SIN(phi) * F4COS(theta);
  fz = mass * g * F4COS(phi) * F4COS(theta) + thrust * F4SIN(dtv);
  xw = qbar_s * (-CD + CY * sb) + fx * ca * cb + fy * sb + fz * sa * cb;
  yw = qbar_s * CY * cb - fx * ca * sb + fy * cb - fz * sa * sb;
  zw = -qbar_s * CL - fx * sa + fz * ca;
  alpha_dot = q - F4TAN(beta) * (p * ca + r * sa) + zw / (mass * V * cb);
  cm = Cm_static + {T['Cm_adot']} * alpha_dot * c / two_v;
  thrust_moment = nz * thrust * F4COS(dtv) - nx * thrust * F4SIN(dtv);
  L = qbar_s * b * Cl; M = qbar_s * c * cm + thrust_moment; N = qbar_s * b * Cn;
  a_rhs = q * r * (Iyy - Izz) + Ixz * p * q + L;
  n_rhs = p * q * (Ixx - Iyy) - Ixz * q * r + N;
  det = Ixx * Izz - Ixz * Ixz;
  p_dot = (Izz * a_rhs + Ixz * n_rhs) / det;
  r_dot = (Ixz * a_rhs + Ixx * n_rhs) / det;
  q_dot = (r * p * (Izz - Ixx) + Ixz * (r * r - p * p) + M) / Iyy;
  beta_dot = p * F4SIN(alpha) - r * F4COS(alpha) + yw / (mass * V);
  v_dot = xw / mass;
  phi_dot = p + F4TAN(theta) * (q * F4SIN(phi) + r * F4COS(phi));
  theta_dot = q * F4COS(phi) - r * F4SIN(phi);
  (void)v_dot; (void)phi_dot; (void)theta_dot;
{chr(10).join(store)}
  }}
}}
"""
    return src


def auto_source(aircraft, free_index: int, scale: float, x0: np.ndarray, par0: np.ndarray,
                header: str = "", free_name: str = "delta_stab", schedules=()) -> str:
    """A complete AUTO-07p C model file (func/stpnt/bcnd/icnd/fopt/pvls) of the aircraft.

    Compiled with -DF4BIF_HARNESS instead, it is a stand-alone program that reads lines
    `x_1 .. x_n par_1 .. par_5` on stdin and prints f(x, par) to 17 digits (used by the tests)."""
    n = aircraft.n
    ia = aircraft.state_names.index("alpha")
    deg = float(units.to_display("alpha", 1.0))
    cfac = float(units.to_display(free_name, 1.0))
    x0 = np.asarray(x0, float)
    par0 = np.asarray(par0, float)
    comment = "\n".join(" * " + ln for ln in header.splitlines())
    start = "\n".join(f"  u[{i}] = {_num(v)};" for i, v in enumerate(x0))
    start += "\n" + "\n".join(f"  par[{i}] = {_num(v)};" for i, v in enumerate(par0))
    return f"""/*
{comment}
 */
#include <math.h>
#include <stdio.h>
{REAL_MACROS}{rhs_source(aircraft, free_index, scale, schedules)}
#ifdef F4BIF_HARNESS
int main(void)
{{
  double x[{n}], par[5], f[{n}];
  int i;
  for (;;) {{
    for (i = 0; i < {n}; i++) if (scanf("%lf", &x[i]) != 1) return 0;
    for (i = 0; i < 5; i++) if (scanf("%lf", &par[i]) != 1) return 1;
    f4_rhs(x, par, f);
    for (i = 0; i < {n}; i++) printf("%.17e%c", f[i], i + 1 < {n} ? ' ' : '\\n');
  }}
}}
#else
#include "auto_f2c.h"

int func(integer ndim, const doublereal *u, const integer *icp, const doublereal *par, integer ijac,
         doublereal *f, doublereal *dfdu, doublereal *dfdp)
{{
  f4_rhs(u, par, f);
  return 0;
}}

int stpnt(integer ndim, doublereal t, doublereal *u, doublereal *par)
{{
{start}
  par[{PAR_ALPHA_DEG - 1}] = u[{ia}] * {_num(deg)};
  par[{PAR_CONTROL_DEG - 1}] = par[{free_index}] * F4_MULT[{free_index}] * {_num(cfac)};
  return 0;
}}

int bcnd(integer ndim, const doublereal *par, const integer *icp, integer nbc, const doublereal *u0,
         const doublereal *u1, integer ijac, doublereal *fb, doublereal *dbc) {{ return 0; }}
int icnd(integer ndim, const doublereal *par, const integer *icp, integer nint, const doublereal *u,
         const doublereal *uold, const doublereal *udot, const doublereal *upold, integer ijac,
         doublereal *fi, doublereal *dint) {{ return 0; }}
int fopt(integer ndim, const doublereal *u, const integer *icp, const doublereal *par, integer ijac,
         doublereal *fs, doublereal *dfdu, doublereal *dfdp) {{ return 0; }}

int pvls(integer ndim, const doublereal *u, doublereal *par)
{{
  /* output-only parameters: PAR({PAR_ALPHA_DEG}) alpha (deg), PAR({PAR_CONTROL_DEG}) the free control as applied ({units.display_unit(free_name) or "SI"}) */
  par[{PAR_ALPHA_DEG - 1}] = u[{ia}] * {_num(deg)};
  par[{PAR_CONTROL_DEG - 1}] = par[{free_index}] * F4_MULT[{free_index}] * {_num(cfac)};
  return 0;
}}
#endif
"""
