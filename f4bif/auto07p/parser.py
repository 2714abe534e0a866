"""Readers for AUTO-07p output: fort.7 / b. (branches), fort.8 / s. (solutions), fort.9 / d. (eigenvalues, multipliers)."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

# AUTO's type codes (ITP mod 10, with sign) -> f4bif's labels (`PointType` spelling; AUTO's TR is NS and
# a fold of cycles, AUTO's LP with IPS=2, is LPC). 4 is a regular output point, 0 an ordinary point.
# Codim-2 points on fold/Hopf curves: -1 BT, -2 CP, -3 ZH, -32 GH (AUTO's own numbering); -5..-8 are the
# strong resonances of cycles, 23, 28, 77, 88 codim-2 points of maps.
AUTO_CODES = {0: "", 4: "RG", -4: "UZ", 1: "BP", 2: "LP", 3: "HB", 5: "LP", 6: "BP", 7: "PD", 8: "TR",
              9: "EP", -9: "MX", -1: "BT", -2: "CP", -3: "ZH", -32: "GH", -5: "R1", -6: "R2", -7: "R3",
              -8: "R4", 23: "LTR", 28: "LPD", 77: "PTR", 88: "TTR"}
F4BIF_LABELS = {1: "BP", 2: "LP", 3: "HB", 5: "LPC", 6: "BP", 7: "PD", 8: "NS", 9: "EP", -9: "EP",
                -4: "UZ", -1: "BT", -2: "CP", -3: "ZH", -32: "GH", -5: "R1", -6: "R2", -7: "R3", -8: "R4",
                23: "LTR", 28: "LPD", 77: "PTR", 88: "TTR"}

_EXP_FIX = re.compile(r"(?<=[0-9.])([+-]\d{2,3})$")


def _float(tok: str) -> float:
    """Fortran floats, including the exponent-without-E form `1.7976+308`."""
    try:
        return float(tok)
    except ValueError:
        fixed = _EXP_FIX.sub(r"E\1", tok)
        try:
            return float(fixed)
        except ValueError:
            raise ValueError(f"not a number in AUTO-07p output: {tok!r}") from None


def _code(itp: int) -> int:
    """ITP as written (may carry 10 x the type of the starting point) -> AUTO type code (as AUTO's own
    reader: GH -32 and the map codes 23/83, 28/78, 77/87, 88 kept whole)."""
    itp = int(itp)
    if itp in (-32, 88):
        return itp
    for code, alias in ((28, 78), (23, 83), (77, 87)):
        if itp in (code, alias):
            return code
    return int(np.sign(itp)) * (abs(itp) % 10)


@dataclass
class AutoBranch:
    """The rows of one branch of a b./fort.7 file. `stable` is AUTO's sign of PT (negative: stable)."""

    number: int
    columns: tuple[str, ...]
    data: np.ndarray          # (N, ncol)
    pt: np.ndarray            # (N,) point numbers (absolute)
    code: np.ndarray          # (N,) AUTO type codes
    label: np.ndarray         # (N,) LAB (0 where none)
    stable: np.ndarray        # (N,) bool
    ips_header: dict = field(default_factory=dict)

    def column(self, name: str) -> np.ndarray:
        try:
            return self.data[:, self.columns.index(name)]
        except ValueError:
            raise KeyError(f"no column {name!r} in AUTO branch {self.number}; have {self.columns}") from None

    @property
    def parameter(self) -> np.ndarray:
        return self.data[:, 0]

    def special_rows(self) -> list[int]:
        return [i for i, c in enumerate(self.code) if c not in (0, 4)]


@dataclass
class AutoSolution:
    """One labelled solution of an s./fort.8 file (equilibrium: one point; cycle: the stored profile)."""

    branch: int
    pt: int
    code: int
    label: int
    ntst: int
    ncol: int
    t: np.ndarray             # (NTPL,) mesh in [0, 1]
    u: np.ndarray             # (NTPL, NDIM)
    icp: np.ndarray           # active parameter indices (1-based, AUTO numbering)
    rldot: np.ndarray
    udot: np.ndarray          # (NTPL, NDIM)
    par: np.ndarray           # (NPAR,) PAR(1..NPAR) at index 0..NPAR-1
    ips: int = 0

    @property
    def type(self) -> str:
        """f4bif's label (LP, HB, BP, LPC, PD, NS, EP, UZ), or '' for regular output points."""
        if self.ips in (2, -2) and self.code == 2:
            return "LPC"
        return F4BIF_LABELS.get(self.code, "")

    @property
    def is_periodic(self) -> bool:
        return self.u.shape[0] > 1

    @property
    def period(self) -> float:
        return float(self.par[10])


@dataclass
class AutoOutput:
    """Everything one AUTO-07p run wrote: branches (b.), labelled solutions (s.) and diagnostics (d.)."""

    branches: list[AutoBranch]
    solutions: list[AutoSolution]
    eigenvalues: dict[tuple[int, int], np.ndarray] = field(default_factory=dict)   # (BR, PT) -> complex
    multipliers: dict[tuple[int, int], np.ndarray] = field(default_factory=dict)

    def special_points(self) -> list[dict]:
        """Labelled special points of every branch: type, label, branch, pt, parameter (first column),
        the row of b. values (dict by column name) and, where stored, the s. solution."""
        sols = {s.label: s for s in self.solutions}
        out = []
        for br in self.branches:
            for i in br.special_rows():
                c = int(br.code[i])
                typ = "LPC" if (c == 2 and br.ips_header.get("IPS") in (2, -2)) else F4BIF_LABELS.get(c, "")
                if not typ:
                    continue
                lab = int(br.label[i])
                out.append({"type": typ, "auto_type": AUTO_CODES.get(c, str(c)), "label": lab,
                            "branch": br.number, "pt": int(br.pt[i]), "parameter": float(br.parameter[i]),
                            "values": dict(zip(br.columns, br.data[i])), "solution": sols.get(lab)})
        return out

    def of_type(self, typ: str) -> list[dict]:
        return [s for s in self.special_points() if s["type"] == typ]

    def solution(self, label: int) -> AutoSolution:
        for s in self.solutions:
            if s.label == label:
                return s
        raise KeyError(f"no solution with label {label}; have {[s.label for s in self.solutions]}")


def read_b(path: str | Path) -> list[AutoBranch]:
    """Parse a fort.7 / b. file into one `AutoBranch` per branch (in file order)."""
    branches: list[AutoBranch] = []
    columns: tuple[str, ...] = ()
    header: dict = {}
    rows: list[list] = []

    def flush():
        if rows:
            a = rows
            branches.append(AutoBranch(
                number=abs(int(a[0][0])), columns=columns,
                data=np.array([r[4] for r in a], dtype=float).reshape(len(a), -1),
                pt=np.array([abs(r[1]) for r in a]), code=np.array([r[2] for r in a]),
                label=np.array([r[3] for r in a]), stable=np.array([r[1] < 0 for r in a]),
                ips_header=dict(header)))
        rows.clear()

    for line in Path(path).read_text().splitlines():
        tok = line.split()
        if not tok:
            continue
        if tok[0] == "0":
            if "PT" in tok and "TY" in tok and "LAB" in tok:
                flush()
                names = line[line.index("LAB") + 3:]
                columns = tuple(s.strip() for s in re.split(r"\s{2,}", names.strip()) if s.strip())
            m = re.search(r"IPS\s*=\s*(-?\d+)", line)
            if m:
                flush()
                header = {"IPS": int(m.group(1))}
            continue
        br, pt, ty, lab = (int(t) for t in tok[:4])
        vals = [_float(t) for t in tok[4:]]
        if rows and abs(br) != abs(rows[-1][0]):
            flush()
        rows.append([br, pt, _code(ty), lab, vals])
    flush()
    return branches


def read_s(path: str | Path) -> list[AutoSolution]:
    """Parse a fort.8 / s. file: every labelled solution with its profile, direction and parameters."""
    lines = Path(path).read_text().splitlines()
    sols: list[AutoSolution] = []
    i = 0
    while i < len(lines):
        if not lines[i].strip():
            i += 1
            continue
        h = [int(t) for t in lines[i].split()]
        if len(h) < 12:
            raise ValueError(f"{path}: line {i + 1} is not an AUTO-07p solution header: {lines[i]!r}")
        ibr, ntot, itp, lab, nfpr, _isw, ntpl, nar, nrowpr, ntst, ncol, npar = h[:12]
        ips = h[14] if len(h) > 14 else 0
        body = lines[i + 1:i + 1 + nrowpr]
        if len(body) < nrowpr:
            raise ValueError(f"{path}: solution label {lab} is truncated ({len(body)} of {nrowpr} rows)")
        vals = " ".join(body).split()
        ndim = nar - 1
        k = ntpl * nar
        prof = np.array([_float(v) for v in vals[:k]]).reshape(ntpl, nar)
        pos = k
        icp = np.array([int(v) for v in vals[pos:pos + nfpr]])
        pos += nfpr
        rldot = np.array([_float(v) for v in vals[pos:pos + nfpr]])
        pos += nfpr
        udot = np.array([_float(v) for v in vals[pos:pos + ntpl * ndim]]).reshape(ntpl, ndim)
        pos += ntpl * ndim
        par = np.array([_float(v) for v in vals[pos:pos + npar]])
        if par.size != npar:
            raise ValueError(f"{path}: solution label {lab}: expected {npar} parameters, found {par.size}")
        sols.append(AutoSolution(branch=abs(ibr), pt=abs(ntot), code=_code(itp), label=lab, ntst=ntst,
                                 ncol=ncol, t=prof[:, 0], u=prof[:, 1:], icp=icp, rldot=rldot, udot=udot,
                                 par=par, ips=ips))
        i += 1 + nrowpr
    return sols


_EIG = re.compile(r"^\s*(-?\d+)\s+(-?\d+)\s+(Eigenvalue|Multiplier)\s+(\d+)\s*:?\s+(\S+)\s+(\S+)")


def read_d(path: str | Path) -> tuple[dict, dict]:
    """Eigenvalues and Floquet multipliers of every point from a fort.9 / d. file, keyed by (BR, PT).

    Only the last block printed for a point is kept (AUTO prints again after locating a special point).
    These values carry AUTO's printed precision (6 significant digits)."""
    eig: dict[tuple[int, int], dict[int, complex]] = {}
    mul: dict[tuple[int, int], dict[int, complex]] = {}
    for line in Path(path).read_text().splitlines():
        m = _EIG.match(line)
        if not m:
            continue
        key = (abs(int(m.group(1))), abs(int(m.group(2))))
        target = eig if m.group(3) == "Eigenvalue" else mul
        j = int(m.group(4))
        d = target.setdefault(key, {})
        if j == 1:
            d.clear()
        d[j] = complex(_float(m.group(5)), _float(m.group(6)))
    pack = lambda t: {k: np.array([v[j] for j in sorted(v)]) for k, v in t.items()}  # noqa: E731
    return pack(eig), pack(mul)


def read_output(b: str | Path, s: str | Path | None = None, d: str | Path | None = None) -> AutoOutput:
    """Read the b./s./d. triple of one run (s and d optional)."""
    sols = read_s(s) if s is not None and Path(s).exists() and Path(s).stat().st_size else []
    eig, mul = read_d(d) if d is not None and Path(d).exists() else ({}, {})
    return AutoOutput(read_b(b), sols, eig, mul)
