"""The data layout shared by the compiled aircraft kernels (`fast`) and their Python side (`compiled_model`).

Index constants only: where each parameter, state, table and scratch value sits in the arrays `iv` (integers),
`fv` (floats) and `work` (scratch of one point) that `compiled_model.CompiledModel` packs and the kernels of
`fast` read. numba keeps a global's value in its cache of the kernels, so `fast.py` imports these names and
its cache fingerprint (`aot.fingerprint`) covers this file too.
"""

from __future__ import annotations

from f4bif.facts import CONTROL_NAMES, SAS_STATE_NAMES, STATE_NAMES

from .tables import COEFFICIENTS, VARIABLE_INDEX, VARIABLES_2D

H = 1e-30

N_X8 = len(STATE_NAMES)       # the 8 rigid-body states
N_U = len(CONTROL_NAMES)      # the 5 controls
N_COEF = len(COEFFICIENTS)    # the 24 tables
N_VAR = len(VARIABLES_2D)     # the second variables a 2-D table may have
# the index of each second variable (`tables.VARIABLE_INDEX`)
V_BETA, V_STAB, V_PHAT, V_RHAT = (VARIABLE_INDEX[v] for v in ("beta", "delta_stab", "phat", "rhat"))

# index of each rigid-body state in the 8 states [p, q, r, alpha, beta, V, phi, theta] (and of its derivative)
X8_P, X8_Q, X8_R, X8_ALPHA, X8_BETA, X8_V, X8_PHI, X8_THETA = (
    STATE_NAMES.index(s) for s in ("p", "q", "r", "alpha", "beta", "V", "phi", "theta"))
# index of the SAS states in the order-10 state vector (after the 8 rigid-body states)
X10_WASHOUT, X10_RUDDER = (N_X8 + SAS_STATE_NAMES.index(s) for s in ("r_washout", "delta_r_act"))
# index of each control in u
U_STAB, U_AIL, U_RUD, U_THRUST, U_TV = (
    CONTROL_NAMES.index(c) for c in ("delta_stab", "delta_a", "delta_r", "thrust", "delta_tv"))

# the parameter vector `prm` (mass, inertia, geometry, air, nozzle, SAS gains; P_SAS = 1.0 at order 10)
(P_MASS, P_IXX, P_IYY, P_IZZ, P_IXZ, P_S, P_B, P_C, P_RHO, P_G, P_NX, P_NZ,
 P_KR, P_TAUW, P_TAUA, P_SAS) = range(16)
N_PRM = P_SAS + 1

# the float array `fv`: prm first (so the P_* are fv indices too), the held values of the 8 states (0 where
# free), the alpha range of the tables, the range (lo, hi) of each second variable (V_* order; -inf, inf
# where no table depends on it), then the tables from F_TABLES at the offsets stored in `iv`
F_PRM = 0
F_HELD = F_PRM + N_PRM
F_RNG = F_HELD + N_X8
F_ALPHA_LO, F_ALPHA_HI = F_RNG, F_RNG + 1
F_VAR = F_RNG + 2                 # lo of variable v at F_VAR + 2 v, hi at F_VAR + 2 v + 1
F_BETA_LO, F_BETA_HI = F_VAR + 2 * V_BETA, F_VAR + 2 * V_BETA + 1
F_TABLES = F_VAR + 2 * N_VAR

# the integer array `iv`
I_IA, I_IB = 0, 1                 # index of alpha and of beta in x
I_IMAP = 2                        # N_X8 entries: where each of the 8 states is in x (-1: held)
I_OMAP = I_IMAP + N_X8            # N_X8 entries: where each derivative goes in x-dot (the same map)
I_NG = I_OMAP + N_X8              # number of distinct alpha grids of the 1-D tables
# padded alpha-grid size; most polynomial coefficients of a 1-D table; the numbers of 1-D and of 2-D tables;
# 1 if a 2-D table depends on delta_stab, phat or rhat (their range is then checked), else 0
I_M1, I_KMAX, I_N1, I_N2, I_XVARS = range(I_NG + 1, I_NG + 6)
# offsets in fv of the 1-D breakpoints and the 1-D coefficients; offset in iv of the 2-D table records;
# offset in iv of the locator records of the 1-D alpha grids (I_NG records); 1 if every 1-D table is on
# grid 0 with I_KMAX coefficients (then at interval i the coefficients of table t, power k are at
# I_OCOEF + (i * I_N1 + t) * I_KMAX + k, one cell after the other)
I_OBP, I_OCOEF, I_O2D, I_OLOC, I_ONEGRID = range(I_XVARS + 1, I_XVARS + 6)
# from here: the size of each alpha grid (I_NG entries), the grid of each 1-D table (I_N1), the number of
# polynomial coefficients of each 1-D table (I_N1), the coefficient index (COEFFICIENTS order) of each
# 1-D table (I_N1); then at I_O2D one record of D2_SIZE ints per 2-D table; then the locator records
# and their bucket tables
I_NBP = I_ONEGRID + 1
# a 2-D table's record: its target slot (the coefficient index), the V_* index of its second variable, its
# alpha and second grid sizes, its numbers of polynomial coefficients in alpha and in the second variable,
# the offsets in fv of its alpha grid, its second grid and its cells, 1 for an increment table (its
# value added to the slot) or 0 for a base table (stored into it), and the offsets in iv of the locator
# records of its alpha grid and of its second grid
D2_COEF, D2_VAR, D2_NXS, D2_NXT, D2_KS, D2_KT, D2_OXS, D2_OXT, D2_OCC, D2_ADD, D2_LXS, D2_LXT = range(12)
D2_SIZE = 12
# a locator record (`_find`) of one strictly increasing grid a: the offset of a in fv, its size, the number
# nb of equal buckets its range [a[0], a[-1]] is cut into, the offset in iv of the bucket table (nb ints:
# for bucket k, an interval near the one holding a[0] + k (a[-1] - a[0]) / nb) and the offset in fv of
# nb / (a[-1] - a[0])
LOC_OFF, LOC_M, LOC_NB, LOC_OB, LOC_OW = range(5)
LOC_SIZE = 5
LOC_MAX_BUCKETS = 4096

# the scratch vector `work` of one point: the 8 states (held ones filled in), the 24 table values
# (COEFFICIENTS order), the 8 state derivatives
W_X8 = 0
W_TABLES = W_X8 + N_X8
W_XDOT8 = W_TABLES + N_COEF
N_WORK = W_XDOT8 + N_X8


def _w(name: str) -> int:
    """Index in `work` of the value of table `name`."""
    return W_TABLES + COEFFICIENTS.index(name)


W_Cl_beta = _w("Cl_beta")
W_CL_0, W_CL_de, W_CL_q, W_CD_0, W_CD_de = (_w(n) for n in ("CL_0", "CL_de", "CL_q", "CD_0", "CD_de"))
W_CY_beta, W_CY_da, W_CY_dr, W_CY_p, W_CY_r = (_w(n) for n in ("CY_beta", "CY_da", "CY_dr", "CY_p", "CY_r"))
W_Cl_da, W_Cl_dr, W_Cl_p, W_Cl_r = (_w(n) for n in ("Cl_da", "Cl_dr", "Cl_p", "Cl_r"))
W_Cm_0, W_Cm_de, W_Cm_q, W_Cm_adot = (_w(n) for n in ("Cm_0", "Cm_de", "Cm_q", "Cm_adot"))
W_Cn_beta, W_Cn_da, W_Cn_dr, W_Cn_p, W_Cn_r = (_w(n) for n in ("Cn_beta", "Cn_da", "Cn_dr", "Cn_p", "Cn_r"))


# ----------------------------------------------------------------------------------------------------
# The closed loop of a simulation (`fast.closed_loop_rhs` and the batch kernels; packed by
# `f4bif.simulate.compiled`)

RHS_OK, RHS_CLAMPED, RHS_GENERAL = 0, 1, -1

# program part kinds (the 4 parameters of each part in `cf`; a table's are the offset of its times in cf and
# their number, its values following its times)
K_CONSTANT, K_STEP, K_RAMP, K_PULSE, K_DOUBLET, K_TABLE = range(6)

# the header of the integer array `ci`: counts, then offsets of each block in ci and in cf
(C_N, C_M, C_NPART, C_NSCHED, C_NFB, C_NSTATIC, C_NDYN,
 C_IPART, C_ISCHED, C_IFB, C_ISTATIC, C_IDYN,
 C_FU0, C_FPART, C_FSCHED, C_FFB, C_FSTATIC, C_FDYN, C_FCLAMP) = range(19)
C_HEAD = 19
FB_I, FB_F = 6, 3             # ints and floats of one feedback law

# per-trajectory counters of the batch kernels
N_STEPS, N_RHS, N_CLAMPED = range(3)
BATCH_ROWS = 64             # trajectories per compiled call (progress and Ctrl-C between calls)


def digest() -> str:
    """12 hex digits of every constant above, names and values. numba's cache of `fast.py`'s kernels is
    renewed only when fast.py itself changes, so fast.py holds this digest (`fast.LAYOUT_DIGEST`) and
    refuses to import when it differs: a change here must be written into fast.py, which recompiles them."""
    import hashlib  # deferred: only for the digest

    items = sorted((k, repr(v)) for k, v in globals().items()
                   if not k.startswith("_") and isinstance(v, (int, float, str, tuple, list, dict)))
    return hashlib.sha256(repr(items).encode()).hexdigest()[:12]
