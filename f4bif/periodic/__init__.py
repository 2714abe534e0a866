"""Periodic orbits: orthogonal collocation, continuation from Hopf points, Floquet multipliers, LPC/PD/NS/BP,
two-parameter LPC, PD, NS and fixed-period curves, and the normal forms of LPC, PD and NS points.

The names below are imported from their modules on first use, so that importing one module of the
package (its options, say) does not load the whole engine."""

from __future__ import annotations

from f4bif.lazy import lazy_names

# name -> module of the package that defines it
_EXPORTS = {
    "continue_periodic": "continue_",
    "HopfStart": "hopf_start",
    "OrbitStart": "hopf_start",
    "PeriodicOptions": "options",
    "PDStart": "switching",
    "pd_start": "switching",
    "BPStart": "switching",
    "bp_start": "switching",
    "CycleCurve": "cycle_curves",
    "continue_lpc": "cycle_curves",
    "continue_pd": "cycle_curves",
    "continue_ns": "cycle_curves",
    "continue_fixed_period": "cycle_curves",
    "CycleNormalForm": "normal_forms",
    "cycle_normal_form": "normal_forms",
    "point_normal_form": "normal_forms",
}
__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_names(__name__, _EXPORTS, globals())
