# f16-hifi (f4bif/data/aircraft/f16-hifi) with its stabilator split in two commands for the tailoring
# study of cases/f16_tailor.yaml: the pilot's delta_p and a scheduled increment delta_s, the stabilator
# angle that every table reads being delta_h = delta_p + delta_s limited to the travel -25 ... 25 deg (a
# derived variable). With delta_s = 0 this is f16-hifi exactly (tests/test_f16_study.py checks that the
# rest of the file is the shipped one). The tables are the shipped files.
format: f4bif-aircraft/1
name: f16-hifi-split
title: F-16 high-fidelity model (NASA TP-1538 tables via the UMN F-16 simulation)
provenance: >
  Wind-tunnel-based tables of NASA TP-1538 (Nguyen et al., 1979; a US Government work) as transcribed in the
  data files of the University of Minnesota "Non-linear F-16 Simulation" (R. S. Russell, 2003); five public
  copies compared value for value and found identical. Numbers only, reformatted; none of the UMN code.
  Build-up, leading-edge-flap schedule and constants as in the UMN plant (docs/f16.md).

weight: 20490.446 lbf    # m = 636.94 slug at g = 32.17 ft/s^2
gravity: 32.17 ft/s^2
inertia: {Ixx: 9496 slug*ft^2, Iyy: 55814 slug*ft^2, Izz: 63100 slug*ft^2, Ixz: 982 slug*ft^2}
geometry: {S: 300 ft^2, b: 30 ft, cbar: 11.32 ft}
atmosphere: stevens-lewis-f16
cg:
  reference: 0.35        # moment reference of every table, fraction of cbar, positive aft
  parameter: xcg
  default: 0.30          # UMN default
parameters:
  # 1: the pitch-rate term of CZ as the UMN plant codes it, (Czq + dCz_lef*d_lef)*qhat (the static LEF
  # increment); 0: the intended (Czq + delta_Czq_lef*d_lef)*qhat. No effect at q = 0.
  umn_czq: 1
  # 1: add the deep-stall pitching-moment increment delta_Cm_ds (table delta_Cm_ds below) to Cm; 0 (default,
  # as the UMN plant): no increment. The package has no table for it: switching it on needs a file
  # delta_Cm_ds.csv in this directory (or a copy of it) over (alpha, delta_h).
  deep_stall: 0
condition: {altitude: 0 ft, speed: 500 ft/s}

controls:
  thrust:  {unit: lbf, travel: [1000, 19000], default: 2000, rate: 10000 lbf/s}   # direct input, +x body
  delta_p: {unit: deg, travel: [-25, 25], rate: 60 deg/s, role: pitch}    # pilot stabilator command
  delta_s: {unit: deg, travel: [-25, 25], rate: 60 deg/s, default: 0}    # scheduled stabilator increment
  delta_a: {unit: deg, travel: [-21.5, 21.5], rate: 80 deg/s, role: roll}  # aileron, + gives left roll
  delta_r: {unit: deg, travel: [-30, 30], rate: 120 deg/s, role: yaw}     # rudder, + gives nose left

engine: {model: thrust, control: thrust}   # no engine dynamics, no angular momentum (UMN plant)

# Leading-edge flap: the UMN steady schedule (its trim's law), flap in deg limited to 0 ... 25, and the
# LEF weight d_lef = 1 - delta_lef/25deg (1 with the flap up, 0 fully down). qbar/ps = V^2/(3430 T).
derived:
  delta_h:     # the stabilator (+ trailing edge down), as f16-hifi's control
    unit: deg
    terms:
      - {constant: 1, times: [delta_p/1deg]}
      - {constant: 1, times: [delta_s/1deg]}
    limit: [-25, 25]
  delta_lef:
    unit: deg
    terms:
      - {constant: 1.38, times: [alpha/1deg]}
      - {constant: -9.05, times: [qbar/ps]}
      - {constant: 1.45}
    limit: [0, 25]
  d_lef:
    unit: "1"
    terms:
      - {constant: 1}
      - {constant: -1, times: [delta_lef/25deg]}

# Multilinear, no extrapolation (the UMN lookup refuses points outside a grid), except along alpha above
# 45 deg for the ALPHA2 (LEF) tables: there d_lef = 0 (the flap is at 25 deg from alpha ~ 17-21 deg on),
# so the value never counts; the UMN plant as distributed cannot be evaluated there at all.
tables:
  Cx: {file: ../../f4bif/data/aircraft/f16-hifi/Cx.csv, axes: {alpha: deg, beta: deg, delta_h: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CX0120_ALPHA1_BETA1_DH1_201.dat (git blob 66c71cdc4e2e); numbers only"}
  Cz: {file: ../../f4bif/data/aircraft/f16-hifi/Cz.csv, axes: {alpha: deg, beta: deg, delta_h: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CZ0120_ALPHA1_BETA1_DH1_301.dat (git blob be36c6838c8e); numbers only"}
  Cm: {file: ../../f4bif/data/aircraft/f16-hifi/Cm.csv, axes: {alpha: deg, beta: deg, delta_h: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CM0120_ALPHA1_BETA1_DH1_101.dat (git blob b6f1cb54d9dc); numbers only"}
  Cy: {file: ../../f4bif/data/aircraft/f16-hifi/Cy.csv, axes: {alpha: deg, beta: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CY0320_ALPHA1_BETA1_401.dat (git blob 086d2df67cd0); numbers only"}
  Cn: {file: ../../f4bif/data/aircraft/f16-hifi/Cn.csv, axes: {alpha: deg, beta: deg, delta_h: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CN0120_ALPHA1_BETA1_DH2_501.dat (git blob 31a7396a1396); numbers only"}
  Cl: {file: ../../f4bif/data/aircraft/f16-hifi/Cl.csv, axes: {alpha: deg, beta: deg, delta_h: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CL0120_ALPHA1_BETA1_DH2_601.dat (git blob c200d53cccf4); numbers only"}
  Cx_lef: {file: ../../f4bif/data/aircraft/f16-hifi/Cx_lef.csv, axes: {alpha: deg, beta: deg}, extrapolate: {alpha: above},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CX0820_ALPHA2_BETA1_202.dat (git blob 165b17d76013); numbers only; alpha above 45 deg extrapolated, enters only multiplied by d_lef = 0 there"}
  Cz_lef: {file: ../../f4bif/data/aircraft/f16-hifi/Cz_lef.csv, axes: {alpha: deg, beta: deg}, extrapolate: {alpha: above},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CZ0820_ALPHA2_BETA1_302.dat (git blob eeb70dce1b58); numbers only; alpha above 45 deg extrapolated, enters only multiplied by d_lef = 0 there"}
  Cm_lef: {file: ../../f4bif/data/aircraft/f16-hifi/Cm_lef.csv, axes: {alpha: deg, beta: deg}, extrapolate: {alpha: above},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CM0820_ALPHA2_BETA1_102.dat (git blob d6f4920945db); numbers only; alpha above 45 deg extrapolated, enters only multiplied by d_lef = 0 there"}
  Cy_lef: {file: ../../f4bif/data/aircraft/f16-hifi/Cy_lef.csv, axes: {alpha: deg, beta: deg}, extrapolate: {alpha: above},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CY0820_ALPHA2_BETA1_402.dat (git blob 535792243e74); numbers only; alpha above 45 deg extrapolated, enters only multiplied by d_lef = 0 there"}
  Cn_lef: {file: ../../f4bif/data/aircraft/f16-hifi/Cn_lef.csv, axes: {alpha: deg, beta: deg}, extrapolate: {alpha: above},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CN0820_ALPHA2_BETA1_502.dat (git blob 7851ab06c4c4); numbers only; alpha above 45 deg extrapolated, enters only multiplied by d_lef = 0 there"}
  Cl_lef: {file: ../../f4bif/data/aircraft/f16-hifi/Cl_lef.csv, axes: {alpha: deg, beta: deg}, extrapolate: {alpha: above},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CL0820_ALPHA2_BETA1_602.dat (git blob bdd9261e3f10); numbers only; alpha above 45 deg extrapolated, enters only multiplied by d_lef = 0 there"}
  Cxq: {file: ../../f4bif/data/aircraft/f16-hifi/Cxq.csv, axes: {alpha: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CX1120_ALPHA1_204.dat (git blob 3c12d78f8dc1); numbers only"}
  Czq: {file: ../../f4bif/data/aircraft/f16-hifi/Czq.csv, axes: {alpha: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CZ1120_ALPHA1_304.dat (git blob 785111cc7b1f); numbers only"}
  Cmq: {file: ../../f4bif/data/aircraft/f16-hifi/Cmq.csv, axes: {alpha: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CM1120_ALPHA1_104.dat (git blob e2b80900b507); numbers only"}
  Cyp: {file: ../../f4bif/data/aircraft/f16-hifi/Cyp.csv, axes: {alpha: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CY1220_ALPHA1_408.dat (git blob b8a65602f63b); numbers only"}
  Cyr: {file: ../../f4bif/data/aircraft/f16-hifi/Cyr.csv, axes: {alpha: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CY1320_ALPHA1_406.dat (git blob 8dd2749670b9); numbers only"}
  Cnr: {file: ../../f4bif/data/aircraft/f16-hifi/Cnr.csv, axes: {alpha: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CN1320_ALPHA1_506.dat (git blob effedf03beac); numbers only"}
  Cnp: {file: ../../f4bif/data/aircraft/f16-hifi/Cnp.csv, axes: {alpha: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CN1220_ALPHA1_508.dat (git blob c85ff7a3f004); numbers only"}
  Clp: {file: ../../f4bif/data/aircraft/f16-hifi/Clp.csv, axes: {alpha: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CL1220_ALPHA1_608.dat (git blob e75904397218); numbers only"}
  Clr: {file: ../../f4bif/data/aircraft/f16-hifi/Clr.csv, axes: {alpha: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CL1320_ALPHA1_606.dat (git blob e2e02fafba43); numbers only"}
  delta_Cxq_lef: {file: ../../f4bif/data/aircraft/f16-hifi/delta_Cxq_lef.csv, axes: {alpha: deg}, extrapolate: {alpha: above},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CX1420_ALPHA2_205.dat (git blob d3cc7536e2e8); numbers only; alpha above 45 deg extrapolated, enters only multiplied by d_lef = 0 there"}
  delta_Czq_lef: {file: ../../f4bif/data/aircraft/f16-hifi/delta_Czq_lef.csv, axes: {alpha: deg}, extrapolate: {alpha: above},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CZ1420_ALPHA2_305.dat (git blob b1087f02122d); numbers only; alpha above 45 deg extrapolated, enters only multiplied by d_lef = 0 there"}
  delta_Cmq_lef: {file: ../../f4bif/data/aircraft/f16-hifi/delta_Cmq_lef.csv, axes: {alpha: deg}, extrapolate: {alpha: above},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CM1420_ALPHA2_105.dat (git blob f1564eb6e07c); numbers only; alpha above 45 deg extrapolated, enters only multiplied by d_lef = 0 there"}
  delta_Cyp_lef: {file: ../../f4bif/data/aircraft/f16-hifi/delta_Cyp_lef.csv, axes: {alpha: deg}, extrapolate: {alpha: above},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CY1520_ALPHA2_409.dat (git blob 4115cd913164); numbers only; alpha above 45 deg extrapolated, enters only multiplied by d_lef = 0 there"}
  delta_Cyr_lef: {file: ../../f4bif/data/aircraft/f16-hifi/delta_Cyr_lef.csv, axes: {alpha: deg}, extrapolate: {alpha: above},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CY1620_ALPHA2_407.dat (git blob c3c3e02f971e); numbers only; alpha above 45 deg extrapolated, enters only multiplied by d_lef = 0 there"}
  delta_Cnp_lef: {file: ../../f4bif/data/aircraft/f16-hifi/delta_Cnp_lef.csv, axes: {alpha: deg}, extrapolate: {alpha: above},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CN1520_ALPHA2_509.dat (git blob af978e044097); numbers only; alpha above 45 deg extrapolated, enters only multiplied by d_lef = 0 there"}
  delta_Cnr_lef: {file: ../../f4bif/data/aircraft/f16-hifi/delta_Cnr_lef.csv, axes: {alpha: deg}, extrapolate: {alpha: above},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CN1620_ALPHA2_507.dat (git blob 5ca8f752fdf1); numbers only; alpha above 45 deg extrapolated, enters only multiplied by d_lef = 0 there"}
  delta_Clp_lef: {file: ../../f4bif/data/aircraft/f16-hifi/delta_Clp_lef.csv, axes: {alpha: deg}, extrapolate: {alpha: above},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CL1520_ALPHA2_609.dat (git blob f5ca62f2934c); numbers only; alpha above 45 deg extrapolated, enters only multiplied by d_lef = 0 there"}
  delta_Clr_lef: {file: ../../f4bif/data/aircraft/f16-hifi/delta_Clr_lef.csv, axes: {alpha: deg}, extrapolate: {alpha: above},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CL1620_ALPHA2_607.dat (git blob be7f93710055); numbers only; alpha above 45 deg extrapolated, enters only multiplied by d_lef = 0 there"}
  Cy_r30: {file: ../../f4bif/data/aircraft/f16-hifi/Cy_r30.csv, axes: {alpha: deg, beta: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CY0720_ALPHA1_BETA1_405.dat (git blob 3966bedbec58); numbers only"}
  Cn_r30: {file: ../../f4bif/data/aircraft/f16-hifi/Cn_r30.csv, axes: {alpha: deg, beta: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CN0720_ALPHA1_BETA1_503.dat (git blob d3d092591b35); numbers only"}
  Cl_r30: {file: ../../f4bif/data/aircraft/f16-hifi/Cl_r30.csv, axes: {alpha: deg, beta: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CL0720_ALPHA1_BETA1_603.dat (git blob f419f2611b10); numbers only"}
  Cy_a20: {file: ../../f4bif/data/aircraft/f16-hifi/Cy_a20.csv, axes: {alpha: deg, beta: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CY0620_ALPHA1_BETA1_403.dat (git blob 547e6d04f5b2); numbers only"}
  Cn_a20: {file: ../../f4bif/data/aircraft/f16-hifi/Cn_a20.csv, axes: {alpha: deg, beta: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CN0620_ALPHA1_BETA1_504.dat (git blob fff504f8a702); numbers only"}
  Cl_a20: {file: ../../f4bif/data/aircraft/f16-hifi/Cl_a20.csv, axes: {alpha: deg, beta: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CL0620_ALPHA1_BETA1_604.dat (git blob ac750e1f74a8); numbers only"}
  Cy_a20_lef: {file: ../../f4bif/data/aircraft/f16-hifi/Cy_a20_lef.csv, axes: {alpha: deg, beta: deg}, extrapolate: {alpha: above},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CY0920_ALPHA2_BETA1_404.dat (git blob ee0e6f1f7354); numbers only; alpha above 45 deg extrapolated, enters only multiplied by d_lef = 0 there"}
  Cn_a20_lef: {file: ../../f4bif/data/aircraft/f16-hifi/Cn_a20_lef.csv, axes: {alpha: deg, beta: deg}, extrapolate: {alpha: above},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CN0920_ALPHA2_BETA1_505.dat (git blob 0a987e15095f); numbers only; alpha above 45 deg extrapolated, enters only multiplied by d_lef = 0 there"}
  Cl_a20_lef: {file: ../../f4bif/data/aircraft/f16-hifi/Cl_a20_lef.csv, axes: {alpha: deg, beta: deg}, extrapolate: {alpha: above},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CL0920_ALPHA2_BETA1_605.dat (git blob 5f4d787eef5a); numbers only; alpha above 45 deg extrapolated, enters only multiplied by d_lef = 0 there"}
  delta_Cnbeta: {file: ../../f4bif/data/aircraft/f16-hifi/delta_Cnbeta.csv, axes: {alpha: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CN9999_ALPHA1_brett.dat (git blob 6b11ba2b3446); numbers only"}
  delta_Clbeta: {file: ../../f4bif/data/aircraft/f16-hifi/delta_Clbeta.csv, axes: {alpha: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CL9999_ALPHA1_brett.dat (git blob 85ba1c0d0c41); numbers only"}
  delta_Cm: {file: ../../f4bif/data/aircraft/f16-hifi/delta_Cm.csv, axes: {alpha: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CM9999_ALPHA1_brett.dat (git blob 78777e4fe67a); numbers only"}
  eta_el: {file: ../../f4bif/data/aircraft/f16-hifi/eta_el.csv, axes: {delta_h: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, ETA_DH1_brett.dat (git blob 7f5635b79584); numbers only"}
  delta_Cm_ds: {file: ../../f4bif/data/aircraft/f16-hifi/delta_Cm_ds.csv, axes: {alpha: deg, delta_h: deg}, optional: true,
      provenance: "deep-stall increment of Cm: a slot for a user-supplied table (none is shipped; the UMN plant sets it to zero)"}
  CM1020_unused: {file: ../../f4bif/data/aircraft/f16-hifi/CM1020_unused.csv, axes: {alpha: deg},
      provenance: "NASA TP-1538 via the UMN F-16 simulation, CM1020_ALPHA1_103.dat (git blob 724920e506a6); numbers only; not used by the UMN plant, meaning not identified: not in the build-up"}

# d_a = delta_a/21.5deg, d_r = delta_r/30deg; the _lef, _a20, _a20_lef, _r30 tables are totals, made
# increments against the basic tables at the same (alpha, beta) and delta_h = 0.
aerodynamics:
  axes: body
  coefficients:
    CX:
      - Cx
      - {table: Cx_lef, times: [d_lef]}
      - {table: Cx, constant: -1, at: {delta_h: 0 deg}, times: [d_lef]}
      - {table: Cxq, times: [qhat]}
      - {table: delta_Cxq_lef, times: [d_lef, qhat]}
    CZ:
      - Cz
      - {table: Cz_lef, times: [d_lef]}
      - {table: Cz, constant: -1, at: {delta_h: 0 deg}, times: [d_lef]}
      - {table: Czq, times: [qhat]}
      # umn_czq = 1: + dCz_lef*d_lef*qhat; umn_czq = 0: + delta_Czq_lef*d_lef*qhat
      - {table: Cz_lef, times: [umn_czq, d_lef, qhat]}
      - {table: Cz, constant: -1, at: {delta_h: 0 deg}, times: [umn_czq, d_lef, qhat]}
      - {table: delta_Czq_lef, times: [d_lef, qhat]}
      - {table: delta_Czq_lef, constant: -1, times: [umn_czq, d_lef, qhat]}
    Cm:   # + CZ*(xcgr - xcg), added by f4bif from cg
      - {table: Cm, times: ["table:eta_el"]}
      - {table: Cm_lef, times: [d_lef]}
      - {table: Cm, constant: -1, at: {delta_h: 0 deg}, times: [d_lef]}
      - {table: Cmq, times: [qhat]}
      - {table: delta_Cmq_lef, times: [d_lef, qhat]}
      - delta_Cm
      - {table: delta_Cm_ds, when: deep_stall}     # off by default; needs delta_Cm_ds.csv
    CY:
      - Cy
      - {table: Cy_lef, times: [d_lef]}
      - {table: Cy, constant: -1, times: [d_lef]}
      - {table: Cy_a20, times: [delta_a/21.5deg]}
      - {table: Cy, constant: -1, times: [delta_a/21.5deg]}
      - {table: Cy_a20_lef, times: [d_lef, delta_a/21.5deg]}
      - {table: Cy_lef, constant: -1, times: [d_lef, delta_a/21.5deg]}
      - {table: Cy_a20, constant: -1, times: [d_lef, delta_a/21.5deg]}
      - {table: Cy, times: [d_lef, delta_a/21.5deg]}
      - {table: Cy_r30, times: [delta_r/30deg]}
      - {table: Cy, constant: -1, times: [delta_r/30deg]}
      - {table: Cyr, times: [rhat]}
      - {table: delta_Cyr_lef, times: [d_lef, rhat]}
      - {table: Cyp, times: [phat]}
      - {table: delta_Cyp_lef, times: [d_lef, phat]}
    Cn:   # - CY*(xcgr - xcg)*cbar/b, added by f4bif from cg
      - Cn
      - {table: Cn_lef, times: [d_lef]}
      - {table: Cn, constant: -1, at: {delta_h: 0 deg}, times: [d_lef]}
      - {table: Cn_a20, times: [delta_a/21.5deg]}
      - {table: Cn, constant: -1, at: {delta_h: 0 deg}, times: [delta_a/21.5deg]}
      - {table: Cn_a20_lef, times: [d_lef, delta_a/21.5deg]}
      - {table: Cn_lef, constant: -1, times: [d_lef, delta_a/21.5deg]}
      - {table: Cn_a20, constant: -1, times: [d_lef, delta_a/21.5deg]}
      - {table: Cn, at: {delta_h: 0 deg}, times: [d_lef, delta_a/21.5deg]}
      - {table: Cn_r30, times: [delta_r/30deg]}
      - {table: Cn, constant: -1, at: {delta_h: 0 deg}, times: [delta_r/30deg]}
      - {table: Cnr, times: [rhat]}
      - {table: delta_Cnr_lef, times: [d_lef, rhat]}
      - {table: Cnp, times: [phat]}
      - {table: delta_Cnp_lef, times: [d_lef, phat]}
      - {table: delta_Cnbeta, times: [beta/1deg]}
    Cl:
      - Cl
      - {table: Cl_lef, times: [d_lef]}
      - {table: Cl, constant: -1, at: {delta_h: 0 deg}, times: [d_lef]}
      - {table: Cl_a20, times: [delta_a/21.5deg]}
      - {table: Cl, constant: -1, at: {delta_h: 0 deg}, times: [delta_a/21.5deg]}
      - {table: Cl_a20_lef, times: [d_lef, delta_a/21.5deg]}
      - {table: Cl_lef, constant: -1, times: [d_lef, delta_a/21.5deg]}
      - {table: Cl_a20, constant: -1, times: [d_lef, delta_a/21.5deg]}
      - {table: Cl, at: {delta_h: 0 deg}, times: [d_lef, delta_a/21.5deg]}
      - {table: Cl_r30, times: [delta_r/30deg]}
      - {table: Cl, constant: -1, at: {delta_h: 0 deg}, times: [delta_r/30deg]}
      - {table: Clr, times: [rhat]}
      - {table: delta_Clr_lef, times: [d_lef, rhat]}
      - {table: Clp, times: [phat]}
      - {table: delta_Clp_lef, times: [d_lef, phat]}
      - {table: delta_Clbeta, times: [beta/1deg]}
