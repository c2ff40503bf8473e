"""The compiled kernel's building blocks against the reference: the contact law and the roller
angles within their stated bounds, the bearing force at given (t, u), and exact pit
membership at the one discontinuity of the force (the inner pit entering the load zone)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from millvib.bearing import faults
from millvib.integrate import kernels
from millvib.mill import model
from millvib.parameters import BearingGeometry, CompoundFault, Operation, Parameters


def constants(severity: str = "de3", speed_rpm: float = 1000.0, **kwargs: object
              ) -> model.ModelConstants:
    return model.prepare(Parameters(fault=CompoundFault.preset(severity),
                                    operation=Operation(speed_rpm=speed_rpm), **kwargs))


def test_contact_law_within_stated_bound() -> None:
    rng = np.random.default_rng(1)
    delta = np.concatenate([
        np.geomspace(kernels.DELTA_FLOOR_MM, 1e277, 200_001),
        rng.uniform(1e-6, 1.0, 200_000),  # contact deformations of the mill [mm]
        rng.uniform(0.004, 0.006, 100_000),  # around the axial preload z0*sin(alpha)
        np.nextafter(1.0, [0.0, 2.0]), [1.0, 2.0, 8.0, 512.0],
    ])
    exact = np.power(delta.astype(np.longdouble), np.longdouble(10) / np.longdouble(9))
    rel = np.abs(kernels.pow_10_9(delta).astype(np.longdouble) / exact - 1)
    assert float(rel.max()) < kernels.POW_REL_ERROR_BOUND


def test_contact_law_edges() -> None:
    delta = np.array([0.0, -0.0, -1e-3, -np.inf, np.nan, 1e-271, 5e-324])
    out = kernels.pow_10_9(delta)
    assert np.array_equal(out[:5], np.zeros(5))  # max(delta, 0)^(10/9); NaN is unloaded
    ld = np.longdouble
    floor = float(np.power(ld(kernels.DELTA_FLOOR_MM), ld(10) / ld(9)))
    # below the floor: evaluated at the floor (an absolute error of at most floor^(10/9))
    assert np.all(out[5:] <= floor * (1 + kernels.POW_REL_ERROR_BOUND))
    big = kernels.pow_10_9(np.array([1e277, 1e278, np.inf]))
    assert np.isfinite(big[0]) and np.all(np.isinf(big[1:]))  # overflow as delta**(10/9)


@pytest.mark.parametrize("speed_rpm", [100.0, 2300.0])
@pytest.mark.parametrize("c_stage", [0.0, 0.5, 1.0])
def test_roller_angles_within_stated_bound(speed_rpm: float, c_stage: float) -> None:
    c = constants(speed_rpm=speed_rpm, bearing=BearingGeometry(rollers=46))
    p = kernels.pack(c)
    dt = 6e-6
    ld = np.longdouble
    offsets = ld(2.0) * ld(np.pi) * np.arange(46, dtype=ld) / ld(46)
    for t in (0.0, 0.37, 1.3 - dt, 7.9):
        s, co = kernels.roller_sin_cos(p, t, dt, c_stage)
        phi = offsets + ld(c.omega_c_rad_s) * (ld(t) + ld(c_stage) * ld(dt))
        bound = kernels.ANGLE_ERROR_BOUND * (1.0 + c.omega_c_rad_s * (t + dt))
        assert float(np.max(np.abs(s - np.sin(phi)))) < bound
        assert float(np.max(np.abs(co - np.cos(phi)))) < bound


@pytest.mark.parametrize("formulation", ["paper", "consistent"])
@pytest.mark.parametrize("severity", ["de1", "de6", "healthy"])
def test_bearing_force_matches_reference(formulation: str, severity: str) -> None:
    c = constants(severity, 2300.0, formulation=formulation)
    rng = np.random.default_rng(7)
    # random times, and times packed around the first load-zone passage of the inner pit
    zone = (faults.LOAD_ZONE[0] / c.omega_s_rad_s, faults.LOAD_ZONE[1] / c.omega_s_rad_s)
    t = np.concatenate([rng.uniform(0.0, 1.3, 3000), np.linspace(*zone, 3000)])
    u = rng.normal(0.0, 2e-7, t.size)
    ref = model.bearing_force_at(t, u, c)
    fast = kernels.bearing_force(c, t, u)
    # the scale of one roller's force: healthy sums cancel to rounding noise around 0
    scale = c.rows * math.cos(c.alpha_rad) * kernels.pack(c)[kernels.P_K_HEALTHY] * 0.01
    assert float(np.max(np.abs(fast - ref))) <= 1e-11 * scale


def test_inner_pit_at_the_load_zone_edge_is_exact() -> None:
    """The inner pit entering the load zone (phi_de = 5*pi/4) is the force's one jump (for
    de6 a roller is always over the pit: the pit is wider than the roller spacing); the
    kernel must switch it on at exactly the reference's float."""
    c = constants("de6", 1300.0)
    t_cross = faults.LOAD_ZONE[0] / c.omega_s_rad_s
    t = t_cross + np.arange(-40, 41) * np.spacing(t_cross)
    inside = faults.in_load_zone(faults.inner_fault_angle(t, c.omega_s_rad_s, c.inner_start_rad))
    assert inside.any() and not inside.all()  # the scan straddles the edge
    u = np.full(t.size, 1e-7)
    ref = model.bearing_force_at(t, u, c)
    fast = kernels.bearing_force(c, t, u)
    jump = float(np.ptp(ref))
    assert jump > 100.0  # a real discontinuity [N]
    assert float(np.max(np.abs(fast - ref))) <= 1e-9 * jump


def test_pack_layout() -> None:
    c = constants("de2", 700.0, formulation="consistent")
    p = kernels.pack(c)
    assert p.shape == (kernels.N_PACKED,)
    assert p[kernels.P_M2] == c.m2 and p[kernels.P_Z] == c.rollers
    assert p[kernels.P_OMEGA_C] == c.omega_c_rad_s and p[kernels.P_CONSISTENT] == 1.0
    assert p[kernels.P_OUT_HALF] == 0.5 * faults.outer_fault_angular_width(
        c.outer_width_mm, 0.5 * c.outer_race_diameter_mm)
    assert p[kernels.P_IN_HALF] == 2.0 * c.inner_circumferential_mm / c.outer_race_diameter_mm
    healthy = kernels.pack(constants("healthy"))
    assert healthy[kernels.P_OUTER] == 0.0 and healthy[kernels.P_INNER] == 0.0


def test_packed_layout_covers_every_constant_once() -> None:
    from millvib._compiled import packing

    fields = [f.name for f in dataclasses.fields(model.ModelConstants)]
    names = fields + list(packing.DERIVED)
    assert sorted(packing.SLOT.values()) == list(range(packing.N_PACKED))  # contiguous
    assert len(set(packing.SLOT)) == len(names) == packing.N_PACKED  # one slot each
    assert set(packing.SLOT) == set(names)
    slots = [v for k, v in vars(packing).items() if k.startswith("P_")]
    assert len(set(slots)) == len(slots)  # no two P_ names share a slot
    # Each field travels as itself: a constants object with distinct values per field.
    c = constants("de2", 700.0, formulation="consistent")
    values = {f: float(i + 2) for i, f in enumerate(fields)}
    odd = dataclasses.replace(c, **values)
    with np.errstate(invalid="ignore"):  # the pit widths of these sizes are not needed
        p = kernels.pack(odd)
    for name, value in values.items():
        assert p[packing.SLOT[name]] == value, name
