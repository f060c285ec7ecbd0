"""Validation of the whole tactile pad simulator (geometry → elastic solve → traction →
taxels) against analytic results.

* ``sensor_hertz_sphere``: a rigid sphere (R = 10 mm) on the default pad; the contact
  radius, peak pressure and approach against Hertz (the elastic solve is checked on its
  own in :mod:`tactile_grasp.validation.contact`; this case adds the sampling of the
  object and the integration over taxels).
* ``sensor_wedge_tilt``: a 30° wedge edge; on each face every taxel's shear/normal ratio
  equals tan 30°, with opposite signs (the paper's symmetric-tilt observation).
* ``sensor_load_balance``: an off-centre hex-key edge contact under normal load,
  tangential load and torsion; the taxel forces sum to the applied force (≤ 1 %) and
  their moment about the centre of pressure equals the applied torsion (≤ 2 %).
"""

from __future__ import annotations

import numpy as np

__all__ = ["cases", "hertz_sphere_case", "wedge_tilt_case", "load_balance_case"]


def hertz_sphere_case(force: float = 2.0, radius: float = 10e-3) -> dict:
    from ..contact.hertz import effective_modulus, hertz_sphere
    from ..sensor import PadSimulator, get_pad
    from ..sensor.indenters import sphere_object

    pad = get_pad()
    obj, T = sphere_object(radius)
    fr = PadSimulator(pad, tol=1e-7).simulate(obj, T, normal_force=force)
    E_star = effective_modulus(pad.E, pad.nu, obj.material.E, obj.material.nu)
    h = hertz_sphere(force, radius, E_star)
    sim = {
        "contact_radius_m": float(np.sqrt(fr.truth.contact_area / np.pi)),
        "peak_pressure_Pa": float(fr.truth.peak_pressure),
        "approach_m": float(fr.truth.approach),
        "total_normal_force_N": float(fr.total_force[2]),
    }
    ref = {
        "contact_radius_m": h.contact_radius,
        "peak_pressure_Pa": h.peak_pressure,
        "approach_m": h.approach,
        "total_normal_force_N": force,
    }
    tol = {
        "contact_radius_m": 0.05,
        "peak_pressure_Pa": 0.06,
        "approach_m": 0.05,
        "total_normal_force_N": 0.005,
    }
    err = {k: abs(sim[k] / ref[k] - 1.0) for k in ref}
    return {
        "name": "sensor_hertz_sphere",
        "inputs": {
            "pad": pad.name,
            "radius_m": radius,
            "force_N": force,
            "E_pad_Pa": pad.E,
            "nu_pad": pad.nu,
        },
        "simulated": sim,
        "reference": ref,
        "errors": err,
        "tolerances": tol,
        "passed": all(err[k] <= tol[k] for k in tol),
    }


def wedge_tilt_case(face_angle_deg: float = 30.0, force: float = 3.0) -> dict:
    from ..sensor import get_pad, simulate
    from ..sensor.indenters import wedge_object

    pad = get_pad()
    a = np.deg2rad(face_angle_deg)
    obj, T = wedge_object(a)
    fr = simulate(pad, obj, T, normal_force=force)
    fn, fy = fr.normal, fr.shear[..., 1]
    half = pad.rows // 2
    up, dn = fn[half:] > 0, fn[:half] > 0
    r_up = fy[half:][up] / fn[half:][up]
    r_dn = fy[:half][dn] / fn[:half][dn]
    tilt_up = float(np.degrees(np.arctan(np.median(r_up))))
    tilt_dn = float(np.degrees(np.arctan(-np.median(r_dn))))
    err = {
        "face0_tilt_deg": abs(tilt_up - face_angle_deg),
        "face1_tilt_deg": abs(tilt_dn - face_angle_deg),
        "max_ratio_spread": float(max(np.ptp(r_up), np.ptp(r_dn))),
    }
    tol = {"face0_tilt_deg": 0.01, "face1_tilt_deg": 0.01, "max_ratio_spread": 1e-6}
    return {
        "name": "sensor_wedge_tilt",
        "inputs": {"pad": pad.name, "face_angle_rad": a, "force_N": force},
        "simulated": {"face0_tilt_rad": np.radians(tilt_up), "face1_tilt_rad": np.radians(tilt_dn)},
        "reference": {"face_tilt_rad": a},
        "errors": err,
        "tolerances": tol,
        "passed": all(err[k] <= tol[k] for k in tol),
    }


def load_balance_case() -> dict:
    from ..sensor import get_pad, simulate

    pad = get_pad()
    fn, ft, mz = 3.0, (0.4, 0.2), 2e-3
    fr = simulate(
        pad, "hex_key", normal_force=fn, tangential_force=ft, torsion=mz, roll=np.pi / 6, angle=-0.3
    )
    applied = np.array([ft[0], ft[1], fn])
    total = np.asarray(fr.total_force, float)
    err = {
        "force_rel": float(np.linalg.norm(total - applied) / np.linalg.norm(applied)),
        "torsion_rel": float(abs(fr.torsion / mz - 1.0)),
    }
    tol = {"force_rel": 0.01, "torsion_rel": 0.02}
    return {
        "name": "sensor_load_balance",
        "inputs": {
            "object": "hex_key",
            "roll_rad": np.pi / 6,
            "angle_rad": -0.3,
            "normal_force_N": fn,
            "tangential_force_N": list(ft),
            "torsion_Nm": mz,
        },
        "simulated": {
            "total_force_N": total.tolist(),
            "torsion_Nm": float(fr.torsion),
            "saturated_taxels": int(np.count_nonzero(fr.saturated)),
        },
        "reference": {"total_force_N": applied.tolist(), "torsion_Nm": mz},
        "errors": err,
        "tolerances": tol,
        "passed": all(err[k] <= tol[k] for k in tol) and not fr.saturated.any(),
    }


def cases() -> list[dict]:
    return [hertz_sphere_case(), wedge_tilt_case(), load_balance_case()]
