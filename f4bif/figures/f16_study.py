"""`python -m f4bif.figures.f16_study` (`make f16`): a bifurcation study of the F-16 low-fidelity model
(f4bif/data/aircraft/f16-lofi) and high-fidelity model (f16-hifi) with the method of the paper, every
number from f4bif's own runs.

(a) the level-flight branch (cases/f16_level_flight.yaml): wings-level trims at sea level continued in the
    airspeed, compared point by point with Stevens & Lewis Table 3.6-2 (f4bif/data/checks/);
(b) elevator continuation (cases/f16_elevator.yaml) from the trim at 500 ft/s, 10,000 ft over the tables'
    alpha range, with branch discovery; limit cycles from a Hopf point (cases/f16_periodic.yaml);
    a short time history from the trim (cases/f16_simulate.yaml);
(c), (d) the high-fidelity model over its whole alpha range and the paper's tailoring applied to it
    (f4bif/figures/f16_hifi.py: cases/f16_hifi_*.yaml, f16_tailor.yaml, f16_scheduled.yaml,
    f16_tailor_simulate.yaml).
Writes results/f16_*.h5, results/f16_*.png and results/F16_REPORT.md.
"""

from __future__ import annotations

import argparse
import csv
import pathlib
import time
from importlib import resources

import numpy as np

from f4bif import units
from f4bif.figures import f16_hifi
from f4bif.io.case import load_case, load_case_text
from f4bif.plot import style
from f4bif.plot.diagrams import save_diagram
from f4bif.results import PointType
from f4bif.runs.continue_ import run_continue
from f4bif.runs.level_flight import run_level_flight
from f4bif.runs.periodic import run_periodic
from f4bif.runs.simulate import run_simulate

FT = 0.3048
ROOT = pathlib.Path(__file__).resolve().parents[2]
CASES = ROOT / "cases"


def table_3_6_2() -> list[dict]:
    """The published rows (strings kept: the number of printed digits is the tolerance)."""
    path = resources.files("f4bif") / "data" / "checks" / "stevens_lewis_table_3_6_2.csv"
    lines = [ln for ln in path.read_text(encoding="utf-8").splitlines() if ln and not ln.startswith("#")]
    return list(csv.DictReader(lines))


def half_unit(published: str) -> float:
    """Half a unit of the last printed digit."""
    dec = len(published.split(".")[1]) if "." in published else 0
    return 0.5 * 10.0 ** (-dec)


def level_flight(results: pathlib.Path) -> tuple[list[str], dict]:
    case = load_case(CASES / "f16_level_flight.yaml")
    rows = table_3_6_2()
    speeds = [float(r["V_ftps"]) * FT for r in rows]
    res = run_level_flight(case, min(speeds), max(speeds), speeds=speeds,
                           output=str(results / "f16_level_flight.h5"))
    b = res.branch
    out = ["## (a) Level flight, sea level, xcg 0.35: the trim branch against Table 3.6-2", "",
           f"Wings-level trims continued in the airspeed (unknowns throttle, alpha, beta, delta_e, delta_a, "
           f"delta_r; `cases/f16_level_flight.yaml`): {b.n_points} points from {b.parameter.min() / FT:.1f} to "
           f"{b.parameter.max() / FT:.1f} ft/s ({b.stop_reason}), {res.runtime_s:.1f} s. "
           "Published values: Stevens, Lewis & Johnson (3rd ed.) Table 3.6-2, "
           "`f4bif/data/checks/stevens_lewis_table_3_6_2.csv`. 'trim' is the Newton trim at the published "
           "speed; 'branch' the continuation branch linearly interpolated at that speed; 'digits' is the "
           "largest |trim - published| over the three columns in units of half the last printed digit "
           "(<= 1: agreement to the printed digits). 'unstable' counts eigenvalues of the 9-state model "
           "(power lag included) with positive real part at the trim.", "",
           "| V ft/s | throttle pub / trim / branch | alpha deg pub / trim / branch | delta_e deg pub / trim / "
           "branch | digits | unstable |", "|---|---|---|---|---|---|"]
    worst, worst_branch = 0.0, {"throttle": 0.0, "alpha": 0.0, "delta_e": 0.0}
    n_ok = 0
    for r, t in zip(rows, res.trims):
        got = {"throttle": t["controls"]["throttle"], "alpha": np.degrees(t["states"]["alpha"]),
               "delta_e": np.degrees(t["controls"]["delta_e"])}
        on_b = {"throttle": t["branch"]["throttle"], "alpha": np.degrees(t["branch"]["alpha"]),
                "delta_e": np.degrees(t["branch"]["delta_e"])}
        pub = {"throttle": r["throttle"], "alpha": r["alpha_deg"], "delta_e": r["delta_e_deg"]}
        d = max(abs(got[k] - float(pub[k])) / half_unit(pub[k]) for k in got)
        worst = max(worst, d)
        n_ok += d <= 1.0 + 1e-9
        for k in got:
            worst_branch[k] = max(worst_branch[k], abs(on_b[k] - got[k]))
        out.append(f"| {r['V_ftps']} | {pub['throttle']} / {got['throttle']:.4f} / {on_b['throttle']:.4f} | "
                   f"{pub['alpha']} / {got['alpha']:.4f} / {on_b['alpha']:.4f} | {pub['delta_e']} / "
                   f"{got['delta_e']:.4f} / {on_b['delta_e']:.4f} | {d:.2f} | {t['n_unstable']} |")
    out += ["", f"{n_ok} of {len(rows)} speeds agree with the published throttle, alpha and delta_e to the "
            f"printed digits (largest deviation {worst:.2f} half-units). The branch interpolated between "
            f"its points differs from the exact trims by at most {worst_branch['throttle']:.2e} in throttle, "
            f"{worst_branch['alpha']:.2e} deg in alpha and {worst_branch['delta_e']:.2e} deg in delta_e.", "",
            "Changes of stability along the branch (9-state model at the trimmed controls):", ""]
    for ch in res.changes:
        lam = ch["eigenvalue"]
        out.append(f"* near V = {ch['V'] / FT:.1f} ft/s: unstable eigenvalues {ch['n_unstable'][0]} -> "
                   f"{ch['n_unstable'][1]}, {ch['kind']} (eigenvalue {lam.real:.3g} {lam.imag:+.3g}i 1/s "
                   "beside the crossing)")
    folds = [sp for sp in b.special_points if sp.type == PointType.LP]
    out += ["", f"Folds of the trim branch in V: {len(folds)} within the range.", ""]
    _plot_level(results / "f16_level_flight.png", res, rows)
    return out, {"n_ok": n_ok, "n": len(rows), "worst": worst}


def _plot_level(path: pathlib.Path, res, rows) -> None:
    plt = style.pyplot()
    b = res.branch
    k = np.argsort(b.parameter)
    V = b.parameter[k] / FT
    fig, axes = plt.subplots(3, 1, figsize=(6.5, 8), sharex=True)
    cols = [("throttle", 1.0, "throttle", "throttle"), ("alpha", 180 / np.pi, "alpha_deg", "alpha [deg]"),
            ("delta_e", 180 / np.pi, "delta_e_deg", "delta_e [deg]")]
    stable = b.stable[k]
    for ax, (name, f, col, lab) in zip(axes, cols):
        y = b.states[k, list(b.state_names).index(name)] * f
        ax.plot(V, np.where(stable, y, np.nan), "-", color=style.color(0), label="branch, stable")
        ax.plot(V, np.where(~stable, y, np.nan), "--", color=style.color(0), label="branch, unstable")
        ax.plot([float(r["V_ftps"]) for r in rows], [float(r[col]) for r in rows], "o", mfc="none",
                color=style.color(1), label="Table 3.6-2")
        ax.set_ylabel(lab)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("V [ft/s]")
    axes[0].set_title("F-16 lofi: level flight at sea level, xcg 0.35")
    style.save_figure(fig, str(path))


def _sp_lines(branches) -> list[str]:
    out = ["| branch | type | delta_e deg | alpha deg | V m/s | beta deg | p deg/s | r deg/s | notes |",
           "|---|---|---|---|---|---|---|---|---|"]
    for b in branches:
        names = list(b.state_names)
        for sp in sorted(b.special_points, key=lambda s: s.index):
            x = sp.state
            v = {n: float(units.to_display(n, x[names.index(n)])) for n in ("alpha", "V", "beta", "p", "r")}
            v = {n: (0.0 if abs(val) < 1e-9 else val) for n, val in v.items()}
            note = f16_hifi.hopf_note(sp)
            de = float(units.to_display(b.parameter_name, sp.parameter[b.parameter_name]))
            out.append(f"| {b.id} | {sp.type.value} | {de:.4g} | {v['alpha']:.4g} | {v['V']:.4g} | "
                       f"{v['beta']:.3g} | {v['p']:.3g} | {v['r']:.3g} | {note} |")
    return out


def elevator(results: pathlib.Path) -> tuple[list[str], object]:
    case = load_case(CASES / "f16_elevator.yaml")
    res = run_continue(case, output=str(results / "f16_elevator.h5"), plots=False)
    main = res.branches[0]
    paths = [save_diagram(str(results / f"f16_elevator_{y}.png"), res.branches, x="delta_e", y=[y],
                          title=f"F-16 lofi: {y} vs delta_e (500 ft/s trim, 10,000 ft)") for y in ("alpha", "V")]
    a = np.degrees(main.states[:, list(main.state_names).index("alpha")])
    out = ["## (b) Elevator continuation, 10,000 ft, xcg 0.35", "",
           "Equilibria continued in delta_e from the wings-level trim at 500 ft/s (throttle and the other "
           "controls held at the trim; power lag included, 9 states; `cases/f16_elevator.yaml`) until alpha "
           "leaves the tables' range -10 ... 45 deg or delta_e its travel, then branch discovery "
           f"(`continuation.discover: true`). {len(res.branches)} branch(es), {res.runtime_s:.0f} s.", "",
           f"Main branch: {main.n_points} points, alpha {a.min():.2f} ... {a.max():.2f} deg; stopped: "
           f"{main.stop_reason}. Stable points: {int(np.sum(main.stable))} of {main.n_points}.", ""]
    for b in res.branches[1:]:
        names = list(b.state_names)
        ab = np.degrees(b.states[:, names.index("alpha")])
        rb = np.degrees(b.states[:, names.index("r")])
        pb = np.degrees(b.states[:, names.index("p")])
        out.append(f"* branch {b.id}: {b.n_points} points, alpha {ab.min():.1f} ... {ab.max():.1f} deg, "
                   f"|p| up to {np.abs(pb).max():.1f} deg/s, |r| up to {np.abs(rb).max():.1f} deg/s, "
                   f"{int(np.sum(b.stable))} stable points; stopped: {b.stop_reason}")
    out += ["", "Special points (LP: fold, HB: Hopf, BP: branch point; with linear tables the folds of the "
            "main branch sit on table breakpoints, where the slopes of the tables jump):", ""]
    out += _sp_lines(res.branches)
    out += ["", "Plots: " + ", ".join(f"`{pathlib.Path(p).name}`" for p in paths), ""]
    return out, res


def periodic(results: pathlib.Path, eq_h5: pathlib.Path) -> list[str]:
    p = CASES / "f16_periodic.yaml"
    text = p.read_text().replace("../results/f16_elevator.h5", str(eq_h5))
    case = load_case_text(text, file=str(p), base_dir=str(p.parent))
    res = run_periodic(case, output=str(results / "f16_periodic.h5"))
    out = ["## Limit cycles from a Hopf point", "",
           f"`cases/f16_periodic.yaml`: the family from Hopf point {case.periodic.hopf} (in order along the "
           f"main branch), collocation {case.periodic.options.ntst} x {case.periodic.options.ncol}, "
           f"{res.runtime_s:.0f} s.", ""]
    for fam in res.periodic:
        out += f16_hifi.family_lines(fam, "delta_e", period_digits=3)
    out += ["", "Plots: " + ", ".join(f"`{pathlib.Path(q).name}`" for q in res.plot_paths), ""]
    return out


def simulate(results: pathlib.Path) -> list[str]:
    case = load_case(CASES / "f16_simulate.yaml")
    res = run_simulate(case, output=str(results / "f16_simulate.h5"))
    r = res.result
    names = list(r.state_names)
    a = np.degrees(r.x[:, names.index("alpha")])
    line = f"`cases/f16_simulate.yaml`: {r.t[-1] - r.t[0]:g} s from the trim at 500 ft/s, 10,000 ft with alpha " \
           f"+5 deg and p +10 deg/s; {res.runtime_s:.1f} s; {r.message or 'end reached'}."
    line += f" alpha {a.min():.2f} ... {a.max():.2f} deg."
    return ["## Time history", "", line, "", "Plots: " + ", ".join(f"`{pathlib.Path(q).name}`"
                                                                   for q in res.plot_paths), ""]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m f4bif.figures.f16_study")
    ap.add_argument("--results", default=str(ROOT / "results"))
    args = ap.parse_args(argv)
    results = pathlib.Path(args.results)
    results.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    lines = ["# F-16 bifurcation study (low- and high-fidelity models)", "",
             "Written by `make f16` (`python -m f4bif.figures.f16_study`); every number below comes from "
             "f4bif's own runs of the case files named. Models: `f4bif/data/aircraft/f16-lofi` (sections a, b) "
             "and `f4bif/data/aircraft/f16-hifi` (sections c, d); docs/f16.md.", ""]
    part, summary = level_flight(results)
    lines += part
    part, _ = elevator(results)
    lines += part
    lines += periodic(results, results / "f16_elevator.h5")
    lines += simulate(results)
    t1 = time.perf_counter()
    part, hifi = f16_hifi.hifi_elevator(results)
    lines += part
    lines += f16_hifi.hifi_periodic(results, results / "f16_hifi_elevator.h5")
    lines += f16_hifi.tailoring(results, hifi)
    lines += [f"Run time of the high-fidelity sections {time.perf_counter() - t1:.0f} s.", ""]
    lines += [f"Total run time {time.perf_counter() - t0:.0f} s.", ""]
    (results / "F16_REPORT.md").write_text("\n".join(lines), encoding="utf-8")
    print(f"F16_REPORT.md: level flight {summary['n_ok']}/{summary['n']} speeds to the printed digits; "
          f"{time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
