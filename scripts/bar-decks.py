#!/usr/bin/env python3
"""Writes scenes/bar-particles.k, the seed bar's 10 x 10 x 100 particles as *NODE and
*ELEMENT_SPH cards (free format: full double precision), in the order and at the positions
calor's block lattice gives them (x fastest, centres origin + (i + 1/2) dx)."""
import pathlib

dx = 0.01
n = (100, 10, 10)
root = pathlib.Path(__file__).resolve().parent.parent / "scenes"
lines = [
    "$ The seed bar's particles: 0.1 x 0.1 x 1.0, dx = 0.01 (10 x 10 x 100), node ids 1..10000",
    "$ numbered x fastest, then y, then z. Written by scripts/bar-decks.py; included by",
    "$ bar-dirichlet.k and bar-flux.k.",
    "*NODE",
    "$    nid,x,y,z",
]
nid = 0
for k in range(n[2]):
    for j in range(n[1]):
        for i in range(n[0]):
            nid += 1
            p = [0.0 + (c + 0.5) * dx for c in (i, j, k)]
            lines.append(f"{nid},{p[0]!r},{p[1]!r},{p[2]!r}")
vol = dx * dx * dx
lines += [
    "*ELEMENT_SPH",
    "$ nid, pid, mass (negative: the volume dx^3), nend (elements nid..nend alike)",
    f"1,1,{-vol!r},{nid}",
]
(root / "bar-particles.k").write_text("\n".join(lines) + "\n")


def f10(*vals):
    return "".join(f"{v:>10}" for v in vals)


face = [1 + 100 * j + 1000 * k for k in range(n[2]) for j in range(n[1])]
common_head = [
    "*KEYWORD",
    "*TITLE",
]
common_body = [
    "*CONTROL_SOLUTION",
    "$     SOLN",
    f10(1),
    "*CONTROL_TERMINATION",
    "$   ENDTIM",
    f10(0.1),
    "*DATABASE_BINARY_D3PLOT",
    "$       DT",
    f10(0.025),
    "*PART",
    "bar",
    "$      PID     SECID       MID     EOSID      HGID      GRAV    ADPOPT      TMID",
    f10(1, 1, "", "", "", "", "", 1),
    "*SECTION_SPH",
    "$    SECID      CSLH",
    f10(1, 1.3),
    "*MAT_THERMAL_ISOTROPIC_TITLE",
    "bar",
    "$     TMID       TRO     TGRLC    TGMULT",
    f10(1, 1.0),
    "$       HC        TC",
    f10(1.0, 1.0),
    "*INCLUDE",
    "bar-particles.k",
]


def history(names):
    out = ["*DATABASE_HISTORY_NODE_ID", "$       ID   HEADING"]
    for x, name in names:
        i = round((x - 0.005) / dx)
        nid = 1 + i + 100 * 4 + 1000 * 4
        out.append(f"{nid:>10}{name}")
    return out


def node_list(sid):
    out = ["*SET_NODE_LIST_TITLE", "hot end layer", "$      SID", f10(sid), "$     NID1      NID2 ..."]
    for a in range(0, len(face), 8):
        out.append(f10(*face[a:a + 8]))
    return out


def segments(sid):
    out = ["*SET_SEGMENT", "$      SID", f10(sid), "$       N1        N2        N3        N4"]
    for k in range(n[2] - 1):
        for j in range(n[1] - 1):
            a = 1 + 100 * j + 1000 * k
            # Node order N1..N4 turns about -x by the right-hand rule: the outward normal of
            # the face x = 0.
            out.append(f10(a, a + 1000, a + 1100, a + 100))
    return out


dirichlet = (
    common_head
    + ["Seed example 1: bar 0.1 x 0.1 x 1.0, left layer held at T = 1 (as bar-dirichlet.toml)"]
    + common_body
    + node_list(1)
    + ["*BOUNDARY_TEMPERATURE_SET_ID", "$       ID   HEADING", f"{1:>10}hot end",
       "$     NSID      LCID     CMULT", f10(1, 0, 1.0)]
    + history([(0.105, "x0.105"), (0.255, "x0.255"), (0.505, "x0.505")])
    + ["*END"]
)
flux = (
    common_head
    + ["Seed example 1 with a constant flux q = 1 into the left face (as bar-flux.toml)"]
    + common_body
    + segments(1)
    + ["*BOUNDARY_FLUX_SET_ID", "$       ID   HEADING", f"{1:>10}heated face",
       "$     SSID", f10(1),
       "$     LCID      MLC1      MLC2      MLC3      MLC4", f10(0, 1.0, 1.0, 1.0, 1.0)]
    + history([(0.005, "x0.005"), (0.105, "x0.105")])
    + ["*END"]
)
(root / "bar-dirichlet.k").write_text("$ Written by scripts/bar-decks.py.\n" + "\n".join(dirichlet) + "\n")
(root / "bar-flux.k").write_text("$ Written by scripts/bar-decks.py.\n" + "\n".join(flux) + "\n")
