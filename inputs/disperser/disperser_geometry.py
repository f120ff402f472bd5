"""The aerodynamic disperser of the disperser paper (a Morphologi G3-like capsule), parametric.

The paper (sections 2 and 4.1-4.2, Figs. 1-3) describes the device but gives no dimensions and
its CAD is not public.  Every assumed dimension is a field of `Params` below (the one place; the
scene's page docs/disperser-scene.md lists them with the reason each was chosen, and
`disperser.py table` prints that table from here).

The gas volume, z up, the axis of the capsule on x = y = 0, z = 0 the floor of the capsule:

* the inlet pipe (radius r_inlet, length l_inlet) enters the top at its centre; its top disc is
  the patch `inlet`;
* the inclined (conical) top falls from h_centre at the inlet to h_rim at r_capsule - l_annulus
  and is flat from there to the outer wall (radius r_capsule; l_annulus 0: no flat part): the thin
  annulus between the top and the floor near the wall;
* the floor z = 0 holds the sample well (radius r_well) ringed by the toroidal lip (a half torus
  of minor radius r_lip, centred on the circle of radius r_well + r_lip);
* n_holes tapered holes (diameter d_hole_top at z = 0 down to d_hole_bottom at z = -t_base) on the
  circle of radius r_holes cross the base into
* the post-dispersion duct (radius r_duct, length l_duct), a funnel (length l_funnel) to the
  outlet pipe (radius r_outlet, length l_outlet) whose bottom disc is the patch `outlet`.

Everything else is the patch `walls`.  The solid is built with gmsh's OpenCASCADE kernel and
written as one STL set (inlet.stl, walls.stl, outlet.stl; binary, metres, outward normals) that
serves both the DEM walls (`fix mesh/surface`) and the gas mesh (`snappyHexMesh`).
"""
import math
import struct
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

PATCHES = ("inlet", "walls", "outlet")
# session 9's duct (the defaults until session 10): a funnel from r_duct to a 4 mm outlet pipe;
# the page's $FUNNEL, the tests' contraction case
FUNNEL = {"l_duct": 14.0, "l_funnel": 6.0, "r_outlet": 4.0, "l_outlet": 3.0}
# the parameters whose 0 means "off" (every other one must be positive)
_MAY_BE_ZERO = ("capsule_level", "l_annulus")


def _p(default, unit, meaning, reason):
    return field(default=default, metadata={"unit": unit, "meaning": meaning, "reason": reason})


@dataclass(frozen=True)
class Params:
    """Every assumed dimension of the disperser (lengths in mm) and of its meshes."""
    # --- capsule -------------------------------------------------------------------------
    r_capsule: float = _p(12.0, "mm", "inner radius of the capsule",
                          "assumed 24 mm across (a hand-held capsule, Fig. 1a); with the duct (l_duct) "
                          "the gas volume of the paper's mesh")
    h_centre: float = _p(4.0, "mm", "height of the inclined top at the inlet",
                         "particles lifted by the lip (at r ~ 3-4 mm) hit the top within ~3 mm "
                         "and are reflected outwards-down (paper section 4.3)")
    h_rim: float = _p(1.5, "mm", "height of the annulus at the outer wall",
                      "the 'thin annular region' the gas passes before the holes (section 4.2): "
                      "~14 diameters of the largest (109 um) particles")
    l_annulus: float = _p(5.5, "mm", "radial length of the flat annulus at h_rim inside the outer wall (0 = none)",
                          "the top falls to h_rim at r_capsule - l_annulus (6.5 mm, past the lip) and stays "
                          "there: the 'thin annular region' (section 4.2) is a channel over the holes, and the "
                          "jet runs under the top out to the holes on every capsule mesh (the page's \"The real "
                          "20 ms store of the flat annulus\"); 0: the top inclined down to the outer wall "
                          "(the defaults until session 12)")
    r_inlet: float = _p(2.0, "mm", "radius of the inlet pipe (the pulse nozzle)",
                        "the narrowest section (12.6 mm^2 < the holes' 37.7 mm^2): most of the 0.5 "
                        "bar drop is across it, so the impinging jet exceeds 200 m/s; its 4.1 g/s "
                        "empties the capsule as the paper's (the page's 'More candidates', DE2)")
    l_inlet: float = _p(3.0, "mm", "length of the inlet pipe above the top",
                        "a few diameters, so the inlet patch is away from the jet's origin")
    r_well: float = _p(2.5, "mm", "radius of the flat sample well",
                       "7 mm^3 of powder (Table 3) makes a ~0.36 mm layer (3 diameters of 109 um), "
                       "under the 4 mm jet (Fig. 2, 4a)")
    r_lip: float = _p(0.75, "mm", "minor radius (height) of the toroidal lip",
                      "a bump twice the deposit's height: particles pushed out radially are "
                      "lifted, not slid to the holes (section 4.3)")
    # --- holes ---------------------------------------------------------------------------
    n_holes: int = _p(12, "-", "number of tapered holes", "the paper: twelve (section 4.2)")
    r_holes: float = _p(10.2, "mm", "radius of the circle of hole axes",
                        "in the outer annulus, the mouths' outer edge 0.2 mm inside the wall: the gas "
                        "reaches them after the thin annulus")
    d_hole_top: float = _p(3.2, "mm", "hole diameter at the capsule floor (z = 0)",
                           "tapered (section 4.2): countersunk mouths covering 60 % of the holes' "
                           "circle; 14 cells of 230 um across")
    d_hole_bottom: float = _p(2.0, "mm", "hole diameter at the duct side (z = -t_base)",
                              "throat 18 diameters of a 109 um particle, the throats 3.0 times the "
                              "nozzle's area; 9 cells of 230 um across (the paper's smallest cells "
                              "are near the holes)")
    t_base: float = _p(2.0, "mm", "thickness of the base (length of the holes)",
                       "one throat diameter: a short nozzle")
    # --- post-dispersion duct and outlet ---------------------------------------------------
    r_duct: float = _p(12.0, "mm", "radius of the post-dispersion duct",
                       "as wide as the capsule, so every hole opens into it")
    l_duct: float = _p(13.2, "mm", "length of the duct below the base",
                       "with the funnel and the outlet pipe 17.2 mm of straight duct: the total gas volume "
                       "(8764 mm^3 = 137k cubes of 400 um) and the gas's 2.2 ms below the base")
    l_funnel: float = _p(2.0, "mm", "length of the funnel from r_duct to r_outlet",
                         "with r_outlet = r_duct a straight piece of the duct (a contraction can be set)")
    r_outlet: float = _p(12.0, "mm", "radius of the outlet pipe",
                         "the duct's own: the duct opens at its full width into the Faraday cup the "
                         "disperser sits on (Fig. 1b; 'immediately dispensed into the cup'); a funnel to 4 mm "
                         "made a ring vortex that held the beads (the page's 'The open duct')")
    l_outlet: float = _p(2.0, "mm", "length of the outlet pipe",
                         "with the straight funnel the outlet patch 4 mm below l_duct (a contraction's outlet "
                         "pipe: the patch away from the funnel)")
    # --- surface mesh (STL) ----------------------------------------------------------------
    stl_size: float = _p(0.6, "mm", "largest STL triangle edge",
                         "the volume error (chords) stays below 0.06 % (the holes are 1.4 %)")
    stl_curvature: int = _p(20, "-", "STL triangles per 2 pi of curvature",
                            "holes resolved by >= 20 chords (0.31-0.50 mm)")
    # --- gas mesh (snappyHexMesh) ------------------------------------------------------------
    cell: float = _p(0.46, "mm", "background (blockMesh) cell size",
                     "2 x 230 um: one refinement level gives the paper's smallest cells")
    hole_level: int = _p(1, "-", "refinement level in the ring of the holes and the inlet jet",
                         "0.46 mm / 2 = 230 um near the holes")
    jet_radius: float = _p(2.0, "mm", "radius of the refined cylinder of the inlet jet (floor to inlet)",
                           "the nozzle (17 cells of 230 um across its 4 mm) and the jet impinging on the well")
    ring_width: float = _p(1.7, "mm", "radial half width of the refined ring around r_holes",
                           "beyond the 1.6 mm mouth radius; with it the mesh has 169k cells, 0.373 mm on average")
    ring_above: float = _p(1.5, "mm", "refined ring reaches this far above the floor", "the annulus")
    ring_below: float = _p(2.0, "mm", "and this far below the base", "the jets leaving the holes")
    capsule_level: int = _p(0, "-", "refinement level in the whole capsule (0 < z < h_centre, r < r_capsule; 0 = off)",
                            "off at the defaults' 0.46 mm cells; on cells of 1.1 mm at least 1 (at 0 the flat "
                            "annulus, 1.4 cells high, cuts the capsule off the mesh); 2 there makes the capsule's "
                            "cells the holes' 0.275 mm (the page's \"A finer capsule mesh\")")

    # ------------------------------------------------------------------------------------
    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if f.type in (int, "int"):
                if not isinstance(v, int) or isinstance(v, bool):
                    _bad(f.name, v, "must be an integer")
            elif not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
                _bad(f.name, v, "must be a finite number")
            if f.name in _MAY_BE_ZERO:
                if v < 0:
                    _bad(f.name, v, "must not be negative")
            elif v <= 0:
                _bad(f.name, v, "must be positive")
        p = self
        if p.n_holes < 2:
            _bad("n_holes", p.n_holes, "must be at least 2")
        if p.hole_level > 4:
            _bad("hole_level", p.hole_level, "must be at most 4")
        if p.capsule_level > 4:
            _bad("capsule_level", p.capsule_level, "must be at most 4")
        if p.stl_curvature < 8:
            _bad("stl_curvature", p.stl_curvature, "must be at least 8 (triangles per 2 pi)")
        if p.h_rim > p.h_centre:
            _bad("h_rim", p.h_rim, f"must not exceed h_centre = {p.h_centre} mm (the top is inclined "
                 "down towards the wall)")
        if p.r_capsule - p.l_annulus <= p.r_well + 2 * p.r_lip:
            _bad("l_annulus", p.l_annulus, f"puts the flat annulus over the lip (r_capsule - l_annulus must "
                 f"exceed r_well + 2 r_lip = {p.r_well + 2 * p.r_lip:g} mm)")
        if p.r_inlet >= p.r_well:
            _bad("r_inlet", p.r_inlet, f"must be below r_well = {p.r_well} mm (the jet hits the well)")
        lip_out = p.r_well + 2 * p.r_lip
        if p.top_height(p.r_well + p.r_lip) <= 2 * p.r_lip:
            _bad("r_lip", p.r_lip, "leaves less than its own height between the lip and the top")
        rt = p.d_hole_top / 2
        rmax = max(p.d_hole_top, p.d_hole_bottom) / 2
        if p.r_holes - rt <= lip_out:
            _bad("r_holes", p.r_holes, f"puts the holes on the lip (their inner edge r_holes - "
                 f"d_hole_top/2 = {p.r_holes - rt:g} mm must exceed r_well + 2 r_lip = {lip_out:g} mm)")
        if p.r_holes + rt >= p.r_capsule:
            _bad("r_holes", p.r_holes, f"puts the holes into the capsule wall (r_holes + d_hole_top/2 "
                 f"= {p.r_holes + rt:g} mm, r_capsule = {p.r_capsule} mm)")
        if p.r_holes + rmax >= p.r_duct:
            _bad("r_duct", p.r_duct, f"must exceed r_holes + the hole radius = {p.r_holes + rmax:g} mm "
                 "(every hole opens into the duct)")
        if 2 * p.r_holes * math.sin(math.pi / p.n_holes) <= 2 * rmax + 0.1:
            _bad("n_holes", p.n_holes, f"holes of {2 * rmax:g} mm overlap on the circle of radius "
                 f"{p.r_holes} mm")
        if p.r_outlet > p.r_duct:
            _bad("r_outlet", p.r_outlet, f"must not exceed r_duct = {p.r_duct} mm")
        if p.r_inlet >= p.r_capsule:
            _bad("r_inlet", p.r_inlet, f"must be below r_capsule = {p.r_capsule} mm")
        if p.jet_radius < p.r_inlet:
            _bad("jet_radius", p.jet_radius, f"must be at least r_inlet = {p.r_inlet} mm")
        if p.ring_width <= rmax:
            _bad("ring_width", p.ring_width, f"must exceed the hole radius {rmax:g} mm")
        if p.r_holes - p.ring_width <= 0:
            _bad("ring_width", p.ring_width, f"must be below r_holes = {p.r_holes} mm")
        if p.cell > min(p.h_rim, p.t_base, 2 * p.r_inlet):
            _bad("cell", p.cell, "is larger than the thinnest gap (h_rim, t_base, 2 r_inlet)")

    # --- derived shape ---------------------------------------------------------------------
    def top_height(self, r):
        """Height of the top at radius r (mm): inclined from h_centre at r_inlet to h_rim at
        r_top_end, flat (h_rim) beyond."""
        s = (self.h_centre - self.h_rim) / (self.r_top_end - self.r_inlet)
        return np.maximum(self.h_centre - s * (np.asarray(r, float) - self.r_inlet), self.h_rim)

    @property
    def r_top_end(self):
        """Radius (mm) where the inclined top meets h_rim: r_capsule - l_annulus."""
        return self.r_capsule - self.l_annulus

    @property
    def z_inlet(self):
        return self.h_centre + self.l_inlet

    @property
    def z_outlet(self):
        return -(self.t_base + self.l_duct + self.l_funnel + self.l_outlet)

    @property
    def straight_duct(self):
        """True when the duct runs at its full radius to the outlet (r_outlet == r_duct): its last
        l_funnel + l_outlet are then more duct, not a funnel and an outlet pipe."""
        return self.r_outlet == self.r_duct

    def capsule_profile(self):
        """(r, z) vertices of the capsule's half section (counter-clockwise; the lip is the
        half circle between the 2nd and 3rd vertex, bulging into the gas; with l_annulus > 0 the
        flat annulus top is the edge from the 5th to the 6th vertex)."""
        p = self
        annulus = [(p.r_top_end, p.h_rim)] if p.l_annulus > 0 else []
        return [(0.0, 0.0), (p.r_well, 0.0), (p.r_well + 2 * p.r_lip, 0.0), (p.r_capsule, 0.0),
                (p.r_capsule, p.h_rim)] + annulus + [(p.r_inlet, p.h_centre), (p.r_inlet, p.z_inlet),
                                                     (0.0, p.z_inlet)]

    def duct_profile(self):
        p = self
        z1 = -p.t_base
        z2 = z1 - p.l_duct
        z3 = z2 - p.l_funnel
        z4 = p.z_outlet
        return [(0.0, z1), (0.0, z4), (p.r_outlet, z4), (p.r_outlet, z3), (p.r_duct, z2),
                (p.r_duct, z1)]

    def hole_centres(self):
        """(x, y) of the hole axes (mm); the first on the +x axis."""
        a = 2 * math.pi * np.arange(self.n_holes) / self.n_holes
        return np.column_stack([self.r_holes * np.cos(a), self.r_holes * np.sin(a)])


def _near_hole(p, bbox):
    """True for a curve whose bounding box is one hole's edge (a small circle on a hole axis)."""
    x0, y0, z0, x1, y1, z1 = bbox
    r = max(p.d_hole_top, p.d_hole_bottom) / 2 + 0.1
    if x1 - x0 > 2 * r or y1 - y0 > 2 * r:
        return False
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    return abs(math.hypot(cx, cy) - p.r_holes) < r


class ParamError(ValueError):
    pass


def _bad(name, value, why):
    raise ParamError(f"disperser: parameter {name} = {value!r}: {why}")


def params(overrides=None, file=None):
    """Params from the defaults, a TOML file of overrides (flat `name = value`), and a dict of
    overrides (values may be strings, parsed strictly).  Unknown names are errors."""
    vals = {}
    if file is not None:
        with open(file, "rb") as fh:
            vals.update(tomllib.load(fh))
    vals.update(overrides or {})
    known = {f.name: f for f in fields(Params)}
    clean = {}
    for k, v in vals.items():
        if k not in known:
            raise ParamError(f"disperser: unknown parameter {k!r} (known: {', '.join(known)})")
        want = known[k].type
        if isinstance(v, str):
            try:
                v = int(v) if want in (int, "int") else float(v)
            except ValueError:
                _bad(k, v, "is not a number")
        elif want in (float, "float") and isinstance(v, int) and not isinstance(v, bool):
            v = float(v)
        clean[k] = v
    return Params(**clean)


def parse_sets(items):
    """['name=value', ...] -> dict (for the command line)."""
    out = {}
    for it in items or []:
        if "=" not in it:
            raise ParamError(f"disperser: --set {it!r}: expected NAME=VALUE")
        k, v = it.split("=", 1)
        out[k.strip()] = v.strip()
    return out


# --- closed forms ------------------------------------------------------------------------------
def _revolved_polygon_volume(pts):
    """Volume of the solid swept by the closed (r, z) polygon (counter-clockwise) about z:
    2 pi * integral r dA = 2 pi * contour integral of r^2/2 dz (Green), exact for straight edges."""
    s = 0.0
    n = len(pts)
    for i in range(n):
        (r0, z0), (r1, z1) = pts[i], pts[(i + 1) % n]
        s += (z1 - z0) * (r0 * r0 + r0 * r1 + r1 * r1) / 6.0
    return 2 * math.pi * s


def analytic_volume(p):
    """Exact gas volume (mm^3) of the parametric solid: Pappus for the revolved sections (the lip
    is a half torus, pi^2 (r_well + r_lip) r_lip^2, removed from the capsule) plus n_holes frusta."""
    cap = _revolved_polygon_volume(p.capsule_profile()) - math.pi ** 2 * (p.r_well + p.r_lip) * p.r_lip ** 2
    duct = _revolved_polygon_volume(p.duct_profile())
    r1, r2 = p.d_hole_top / 2, p.d_hole_bottom / 2
    holes = p.n_holes * math.pi * p.t_base * (r1 * r1 + r1 * r2 + r2 * r2) / 3
    return {"capsule": cap, "holes": holes, "duct": duct, "total": cap + holes + duct}


# air and the paper's pulse (section 4.1): design estimates only (the gas solver has its own)
GAMMA, R_AIR, T0 = 1.4, 287.05, 298.15
P_INLET, P_OUTLET = 1.5e5, 1.0e5


def _orifice(p0, p1, area):
    """Isentropic flow from stagnation p0 (T0) through `area` (m^2) to static p1:
    (mass flow kg/s, jet speed m/s), choked below the critical ratio."""
    g = GAMMA
    crit = (2 / (g + 1)) ** (g / (g - 1))
    pr = max(p1 / p0, crit)
    m2 = 2 / (g - 1) * (pr ** (-(g - 1) / g) - 1)
    t = T0 / (1 + (g - 1) / 2 * m2)
    u = math.sqrt(m2 * g * R_AIR * t)
    rho = p0 / (R_AIR * T0) * pr ** (1 / g)
    return rho * u * area, u


def transit_below_base(p, q, v_add=0.0):
    """Closed-form transit times (s) of the duct, the funnel and the outlet pipe of Params p, and
    their sum `below_base`, for a plug flow of q (m^3/s) downward, a body moving at the gas speed
    plus v_add (m/s; 0 for the gas, a particle's terminal speed for a falling particle): each region
    dz / (q / A(z) + v_add) integrated over its length, the funnel a cone from r_duct to r_outlet
    (for v_add = 0 its volume over q)."""
    r1, r2, lf = p.r_duct * 1e-3, p.r_outlet * 1e-3, p.l_funnel * 1e-3
    pipe = lambda r, length: length / (q / (math.pi * r * r) + v_add)   # noqa: E731
    if v_add > 0 and r1 == r2:
        funnel = pipe(r1, lf)                                             # a straight funnel: a pipe
    elif v_add > 0:
        # r linear in z: dz = lf dr / (r2 - r1); pi r^2 / (q + v pi r^2) = (1 - q / (q + v pi r^2)) / v
        a = math.sqrt(v_add * math.pi / q)
        prim = lambda r: (r - math.atan(a * r) / a) / v_add             # noqa: E731
        funnel = lf / (r2 - r1) * (prim(r2) - prim(r1))
    else:
        funnel = math.pi * lf * (r1 * r1 + r1 * r2 + r2 * r2) / 3 / q
    t = {"duct": pipe(r1, p.l_duct * 1e-3), "funnel": funnel, "outlet": pipe(r2, p.l_outlet * 1e-3)}
    t["below_base"] = t["duct"] + t["funnel"] + t["outlet"]
    return t


def capsule_flush(p, p_c, mdot, t_gas=None):
    """Time (s) the mass flow mdot (kg/s) takes to replace the capsule's gas at p_c (Pa), t_gas (K)."""
    rho_c = p_c / (R_AIR * (T0 if t_gas is None else t_gas))
    return analytic_volume(p)["capsule"] * 1e-9 * rho_c / mdot


def design_estimates(p):
    """Quasi-steady estimates of the paper's pulse in this geometry: the inlet nozzle and the holes
    as two isentropic orifices in series (stagnation pressure p_c in the capsule), 1.5 bar -> 1 bar."""
    a_in = math.pi * (p.r_inlet * 1e-3) ** 2
    a_h = p.n_holes * math.pi * (min(p.d_hole_top, p.d_hole_bottom) * 0.5e-3) ** 2
    lo, hi = P_OUTLET, P_INLET
    for _ in range(200):
        pc = 0.5 * (lo + hi)
        if _orifice(P_INLET, pc, a_in)[0] > _orifice(pc, P_OUTLET, a_h)[0]:
            lo = pc
        else:
            hi = pc
    mdot, u_in = _orifice(P_INLET, pc, a_in)
    _, u_h = _orifice(pc, P_OUTLET, a_h)
    _, u_first = _orifice(P_INLET, P_OUTLET, a_in)
    v = analytic_volume(p)
    q = mdot / (P_OUTLET / (R_AIR * T0))          # the volume flow below the base, at 1 bar
    u_duct = q / (math.pi * (p.r_duct * 1e-3) ** 2)
    transit = transit_below_base(p, q)
    return {
        "inlet_area_mm2": a_in * 1e6, "holes_throat_area_mm2": a_h * 1e6,
        "capsule_pressure_bar": pc / 1e5, "mass_flow_g_per_s": mdot * 1e3,
        "inlet_jet_first_m_per_s": u_first, "inlet_jet_steady_m_per_s": u_in,
        "hole_jet_steady_m_per_s": u_h,
        "capsule_flush_ms": capsule_flush(p, pc, mdot) * 1e3,
        "duct_speed_m_per_s": u_duct,
        "duct_transit_ms": transit["duct"] * 1e3,
        "below_base_transit_ms": transit["below_base"] * 1e3,
        "gas_volume_mm3": v["total"],
        "cells_at_400um": v["total"] / 0.4 ** 3,
    }


# --- the solid (gmsh / OpenCASCADE) ----------------------------------------------------------------
def build(p, mesh=True, verbose=False):
    """Builds the solid in gmsh (mm) and meshes its surface.  Returns a dict: cad_volume (mm^3),
    and with mesh: points (N, 3) in mm, and triangles per patch name (M, 3) indices into points.
    The gmsh session is closed on return."""
    import gmsh
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 1 if verbose else 0)
        gmsh.model.add("disperser")
        occ = gmsh.model.occ

        def face(pts, arcs=()):
            tags = [occ.addPoint(r, 0.0, z) for r, z in pts]
            curves = []
            n = len(tags)
            for i in range(n):
                a, b = tags[i], tags[(i + 1) % n]
                if i in arcs:   # the lip: two quarter circles through its crest
                    c = occ.addPoint(p.r_well + p.r_lip, 0.0, 0.0)
                    crest = occ.addPoint(p.r_well + p.r_lip, 0.0, p.r_lip)
                    curves += [occ.addCircleArc(a, c, crest), occ.addCircleArc(crest, c, b)]
                else:
                    curves.append(occ.addLine(a, b))
            return occ.addPlaneSurface([occ.addCurveLoop(curves)])

        cap = face(p.capsule_profile(), arcs=(1,))
        duct = face(p.duct_profile())
        vols = []
        for f in (cap, duct):
            vols += [d for d in occ.revolve([(2, f)], 0, 0, 0, 0, 0, 1, 2 * math.pi) if d[0] == 3]
        # holes: frusta extended by eps into the capsule and the duct (same taper), so the fuse
        # has no coincident faces; the extensions lie inside the gas already
        eps = 0.05
        r1, r2 = p.d_hole_top / 2, p.d_hole_bottom / 2
        slope = (r1 - r2) / p.t_base
        cones = [(3, occ.addCone(x, y, -p.t_base - eps, 0, 0, p.t_base + 2 * eps,
                                 r2 - slope * eps, r1 + slope * eps)) for x, y in p.hole_centres()]
        out, _ = occ.fuse(vols[:1], vols[1:] + cones)
        occ.synchronize()
        if len(out) != 1:
            raise RuntimeError(f"disperser: the fuse gave {len(out)} solids, not one")
        vol_tag = out[0][1]
        res = {"cad_volume": occ.getMass(3, vol_tag)}
        if not mesh:
            return res
        # classify the boundary faces
        groups = {k: [] for k in PATCHES}
        for dim, tag in gmsh.model.getBoundary([(3, vol_tag)], oriented=False):
            x0, y0, z0, x1, y1, z1 = gmsh.model.getBoundingBox(2, abs(tag))
            if abs(z1 - z0) < 1e-6 and abs(z0 - p.z_inlet) < 1e-6:
                groups["inlet"].append(abs(tag))
            elif abs(z1 - z0) < 1e-6 and abs(z0 - p.z_outlet) < 1e-6:
                groups["outlet"].append(abs(tag))
            else:
                groups["walls"].append(abs(tag))
        if not groups["inlet"] or not groups["outlet"]:
            raise RuntimeError(f"disperser: inlet/outlet faces not found: {groups}")
        gmsh.option.setNumber("Mesh.MeshSizeMax", p.stl_size)
        gmsh.option.setNumber("Mesh.MeshSizeMin", 0.0)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", p.stl_curvature)
        # small sizes of the hole edges must not spread over the whole floor and duct ceiling:
        # only the curvature and a field graded away from the hole edges set the size
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
        hole_curves = [abs(t) for d, t in gmsh.model.getEntities(1)
                       if _near_hole(p, gmsh.model.getBoundingBox(1, t))]
        h_hole = math.pi * min(p.d_hole_top, p.d_hole_bottom) / p.stl_curvature
        fd = gmsh.model.mesh.field.add("Distance")
        gmsh.model.mesh.field.setNumbers(fd, "CurvesList", hole_curves)
        gmsh.model.mesh.field.setNumber(fd, "NumPointsPerCurve", 200)
        ft = gmsh.model.mesh.field.add("Threshold")
        gmsh.model.mesh.field.setNumber(ft, "InField", fd)
        gmsh.model.mesh.field.setNumber(ft, "SizeMin", h_hole)
        gmsh.model.mesh.field.setNumber(ft, "SizeMax", p.stl_size)
        gmsh.model.mesh.field.setNumber(ft, "DistMin", 0.0)
        gmsh.model.mesh.field.setNumber(ft, "DistMax", 4 * p.stl_size)
        gmsh.model.mesh.field.setAsBackgroundMesh(ft)
        gmsh.option.setNumber("Mesh.Algorithm", 6)
        gmsh.model.mesh.generate(2)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        pts = coords.reshape(-1, 3)
        index = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
        index[tags.astype(np.int64)] = np.arange(len(tags))
        tris = {}
        for name, surfs in groups.items():
            tl = []
            for s in surfs:
                etypes, _, enodes = gmsh.model.mesh.getElements(2, s)
                for et, en in zip(etypes, enodes):
                    if et != 2:
                        raise RuntimeError(f"disperser: surface {s} has elements of type {et}")
                    tl.append(index[en.astype(np.int64)].reshape(-1, 3))
            tris[name] = np.concatenate(tl)
        res.update(points=pts, triangles=tris)
        return res
    finally:
        gmsh.finalize()


# --- triangle meshes ----------------------------------------------------------------------------
def edges_of(tri):
    """Directed edges (M*3, 2) of triangles (M, 3)."""
    return np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])


def orient_outward(points, tri):
    """Triangles (M, 3) of a closed surface reordered so that every edge is traversed once in each
    direction and the normals point out (positive enclosed volume).  Raises if not closed."""
    tri = tri.copy()
    m = len(tri)
    e = np.sort(edges_of(tri), axis=1)
    key = e[:, 0] * (int(tri.max()) + 1) + e[:, 1]
    order = np.argsort(key, kind="stable")
    ks = key[order]
    if len(ks) % 2 or np.any(ks[0::2] != ks[1::2]) or (len(ks) > 2 and np.any(ks[2::2] == ks[1:-1:2])):
        raise RuntimeError("disperser: the surface is not closed (an edge without exactly two triangles)")
    a, b = order[0::2] % m, order[1::2] % m
    nb = [[] for _ in range(m)]
    for i, j, ea, eb in zip(a, b, order[0::2], order[1::2]):
        nb[i].append((j, ea, eb))
        nb[j].append((i, eb, ea))
    de = edges_of(tri)
    flip = np.zeros(m, dtype=bool)
    seen = np.zeros(m, dtype=bool)
    for start in range(m):
        if seen[start]:
            continue
        seen[start] = True
        stack = [start]
        while stack:
            i = stack.pop()
            for j, ei, ej in nb[i]:
                # directed edge of i (after its flip) and of j (before): consistent if opposite
                ui = de[ei][::-1] if flip[i] else de[ei]
                uj = de[ej]
                same = ui[0] == uj[0]
                want_flip = bool(same)
                if not seen[j]:
                    seen[j] = True
                    flip[j] = want_flip
                    stack.append(j)
                elif flip[j] != want_flip:
                    raise RuntimeError("disperser: the surface is not orientable")
    tri[flip] = tri[flip][:, [0, 2, 1]]
    if signed_volume(points, tri) < 0:
        tri = tri[:, [0, 2, 1]]
    return tri


def signed_volume(points, tri):
    a, b, c = points[tri[:, 0]], points[tri[:, 1]], points[tri[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def write_stl(path, points, tri, name):
    """Binary STL (float32) of triangles (M, 3) with their normals."""
    v = points[tri].astype(np.float64)
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    n /= np.linalg.norm(n, axis=1)[:, None]
    rec = np.zeros(len(tri), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    rec["n"], rec["v"] = n, v
    header = f"tribo-dem disperser {name}".encode()[:80].ljust(80, b" ")
    with open(path, "wb") as fh:
        fh.write(header + struct.pack("<I", len(tri)) + rec.tobytes())


def read_stl(path):
    """(vertices (M, 3, 3) float64, normals (M, 3)) of a binary or ASCII STL."""
    data = Path(path).read_bytes()
    if len(data) >= 84:
        n = struct.unpack("<I", data[80:84])[0]
        if len(data) == 84 + 50 * n:
            rec = np.frombuffer(data[84:], dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
            return rec["v"].astype(np.float64), rec["n"].astype(np.float64)
    verts, norms = [], []
    for line in data.decode().splitlines():
        t = line.split()
        if t[:2] == ["facet", "normal"]:
            norms.append([float(x) for x in t[2:5]])
        elif t and t[0] == "vertex":
            verts.append([float(x) for x in t[1:4]])
    return np.array(verts).reshape(-1, 3, 3), np.array(norms)


def weld(vertices):
    """Indexed mesh from triangle soups: (points (N, 3), triangles (M, 3)); vertices are merged only
    when bit-identical (the STL set shares its float32 vertices exactly)."""
    flat = vertices.reshape(-1, 3)
    pts, inv = np.unique(flat, axis=0, return_inverse=True)
    return pts, inv.reshape(-1, 3)


def write_stl_set(p, outdir, verbose=False):
    """Builds, meshes and writes inlet.stl, walls.stl, outlet.stl (metres) into outdir.
    Returns a summary dict (triangles per patch, volumes in mm^3)."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    res = build(p, verbose=verbose)
    pts = res["points"]
    names = list(res["triangles"])
    allt = np.concatenate([res["triangles"][k] for k in names])
    oriented = orient_outward(pts, allt)
    summary = {"cad_volume_mm3": res["cad_volume"], "stl_volume_mm3": signed_volume(pts, oriented),
               "analytic": analytic_volume(p), "triangles": {}}
    k0 = 0
    for k in names:
        m = len(res["triangles"][k])
        write_stl(outdir / f"{k}.stl", pts * 1e-3, oriented[k0:k0 + m], k)
        summary["triangles"][k] = m
        k0 += m
    return summary


def table_markdown(p=None):
    """The dimensions table of the scene's page (values of p, default Params)."""
    p = p or Params()
    rows = ["| parameter | value | meaning | why this value |", "|---|---|---|---|"]
    for f in fields(Params):
        md = f.metadata
        unit = "" if md["unit"] == "-" else " " + md["unit"]
        rows.append(f"| `{f.name}` | {getattr(p, f.name):g}{unit} | {md['meaning']} | {md['reason']} |")
    return "\n".join(rows)



def section(vertices, axis, value):
    """Cut of a triangle soup (M, 3, 3) by the plane x[axis] = value: the segments (K, 2, 3).
    The crossing point of an edge is computed from its endpoints in a fixed order, so the two
    triangles sharing an edge give the same point to the bit (loops can be joined exactly)."""
    d = vertices[:, :, axis] - value
    pos = d >= 0
    cut = pos.any(axis=1) & ~pos.all(axis=1)
    segs = []
    for v, dd, pp in zip(vertices[cut], d[cut], pos[cut]):
        pts = []
        for i, j in ((0, 1), (1, 2), (2, 0)):
            if pp[i] != pp[j]:
                a, b = (i, j) if tuple(v[i]) < tuple(v[j]) else (j, i)
                t = dd[a] / (dd[a] - dd[b])
                pts.append(v[a] + t * (v[b] - v[a]))
        segs.append(pts)
    return np.array(segs).reshape(-1, 2, 3)


def loops(segs):
    """The closed loops of a section: a list of (K, 3) point arrays (points of each loop).
    Raises if a segment end is not shared by exactly two segments (an open cut)."""
    ends = segs.reshape(-1, 3)
    keys, inv, cnt = np.unique(ends, axis=0, return_inverse=True, return_counts=True)
    if np.any(cnt != 2):
        raise RuntimeError(f"disperser: open section ({int((cnt != 2).sum())} dangling ends)")
    parent = list(range(len(keys)))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i
    for s in range(len(segs)):
        a, b = find(inv[2 * s]), find(inv[2 * s + 1])
        if a != b:
            parent[a] = b
    roots = np.array([find(i) for i in range(len(keys))])
    return [keys[roots == r] for r in np.unique(roots)]
