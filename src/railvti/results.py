"""Result datasets: variables, coordinates, units and attributes of ``docs/scenario.md``.

:func:`simulate` is railvti's one entry point: scenario in, :class:`xarray.Dataset` out.
:func:`write_result` writes a dataset to NetCDF atomically (a temporary file in the same
folder, renamed into place), so a result file is never half-written.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import xarray as xr

from .integrate import RawRun, run
from .scenario import Scenario

__all__ = ["simulate", "to_dataset", "write_result", "read_result", "after_settle", "rms_after_settle",
           "comfort_table", "SUMMARY_KEYS", "COMFORT_KEYS"]

SUMMARY_KEYS = (
    "max_abs_carbody_centre_acceleration",
    "max_contact_force",
    "min_contact_force",
    "max_rail_displacement",
)

COMFORT_KEYS = ("sperling_wz", "iso2631_awk", "iso2631_awb", "en12299_nmvz")
MIN_COMFORT_RECORD = 5.0  # s: one EN 12299 block

_VARIABLES = {
    "carbody_displacement": (("time", "vehicle", "carbody_point"), "m", "car body vertical displacement (down)"),
    "carbody_acceleration": (("time", "vehicle", "carbody_point"), "m s-2", "car body vertical acceleration (down)"),
    "bogie_displacement": (("time", "vehicle", "bogie"), "m", "bogie bounce displacement (down)"),
    "bogie_pitch": (("time", "vehicle", "bogie"), "rad", "bogie pitch angle (front end down)"),
    "wheelset_displacement": (("time", "wheelset"), "m", "wheelset vertical displacement (down)"),
    "contact_force": (("time", "wheelset"), "N", "wheel-rail contact force per wheel (compression)"),
    "irregularity": (("time", "wheelset"), "m", "rail irregularity under the wheel (down)"),
    "rail_displacement": (("time", "rail_point"), "m", "rail vertical displacement (down)"),
    "modal_coordinate": (("time", "vehicle", "mode"), "m", "car body bending modal coordinate"),
}


def to_dataset(scenario: Scenario, raw: RawRun) -> xr.Dataset:
    """Build the result dataset of ``scenario`` from the integrator's arrays."""
    from . import __version__

    n_veh = len(scenario.vehicles)
    coords = {
        "time": ("time", raw.time, {"units": "s", "long_name": "time"}),
        "vehicle": ("vehicle", np.arange(1, n_veh + 1), {"long_name": "vehicle, from the front of the train"}),
        "carbody_point": ("carbody_point", np.array(scenario.carbody_points),
                          {"units": "m", "long_name": "position from the car body's rear end"}),
        "bogie": ("bogie", np.array([1, 2]), {"long_name": "bogie (1 = front)"}),
        "wheelset": ("wheelset", np.arange(1, raw.contact_force.shape[1] + 1),
                     {"long_name": "wheelset, from the front of the train"}),
        "rail_point": ("rail_point", np.array(scenario.rail_points), {"units": "m", "long_name": "track position"}),
        "mode": ("mode", np.arange(1, raw.modal_coordinate.shape[2] + 1), {"long_name": "car body bending mode"}),
    }
    data_vars = {}
    for name, (dims, units, long_name) in _VARIABLES.items():
        data_vars[name] = (dims, getattr(raw, name), {"units": units, "long_name": long_name})
    data_vars["leading_wheelset_position"] = (
        ("time",), scenario.run.start + scenario.run.speed_ms * raw.time,
        {"units": "m", "long_name": "track position of the train's leading wheelset"},
    )
    attrs = {
        "title": scenario.name or "railvti run",
        "Conventions": "CF-1.8",
        "railvti_version": __version__,
        "scenario": scenario.to_toml(),
        "contact_stiffness": raw.contact_stiffness,
        "contact_stiffness_units": "N m-1 (per wheel, wheelsets 1..)",
        "static_wheel_load": raw.static_wheel_load,
        "static_wheel_load_units": "N (per wheel, wheelsets 1..)",
        "carbody_frequencies": raw.carbody_frequencies.ravel(),
        "carbody_frequencies_units": "Hz (free-free bending, vehicle by vehicle, modes 1..N)",
        "max_abs_carbody_centre_acceleration": raw.max_abs_carbody_centre_acceleration,
        "max_abs_carbody_centre_acceleration_units": "m s-2",
        "max_contact_force": raw.max_contact_force,
        "max_contact_force_units": "N",
        "min_contact_force": raw.min_contact_force,
        "min_contact_force_units": "N",
        "max_rail_displacement": raw.max_rail_displacement,
        "max_rail_displacement_units": "m (at each rail point)",
        "steps": raw.n_steps,
        "time_step": scenario.run.time_step,
        "degrees_of_freedom": raw.n_dof,
        "contact_tension_steps": raw.tension_steps,
        "contact_loss_steps": raw.loss_of_contact_steps,
        "settle": scenario.output.settle,
    }
    ds = xr.Dataset(data_vars, coords=coords, attrs=attrs)
    rows = comfort_table(ds)
    if rows:
        shape = (n_veh, ds.sizes["carbody_point"])
        for key in COMFORT_KEYS:
            values = np.array([row[key] for row in rows], dtype=float).reshape(shape)
            ds[key] = (("vehicle", "carbody_point"), values,
                       {"units": "1" if key in ("sperling_wz", "en12299_nmvz") else "m s-2",
                        "long_name": _COMFORT_NAMES[key]})
        notes = sorted({note for row in rows for note in row["notes"]})
        if notes:
            ds.attrs["comfort_notes"] = "; ".join(notes)
    return ds


_COMFORT_NAMES = {
    "sperling_wz": "Sperling ride index W_z (vertical, B_z filter form)",
    "iso2631_awk": "ISO 2631-1 W_k weighted r.m.s. acceleration",
    "iso2631_awb": "ISO 2631-1 / ISO 8041 W_b weighted r.m.s. acceleration",
    "en12299_nmvz": "EN 12299 vertical comfort index N_MV,z",
}


def after_settle(ds: xr.Dataset) -> xr.Dataset:
    """The steps of ``ds`` once the leading wheelset has run ``settle`` metres (attribute).

    The returned dataset's ``settle`` attribute is 0, so applying it again changes nothing.
    """
    x = ds.leading_wheelset_position.values
    keep = (x - x[0]) >= float(ds.attrs.get("settle", 0.0)) - 1e-9
    out = ds.isel(time=np.flatnonzero(keep))
    out.attrs = {**ds.attrs, "settle": 0.0}  # a new dict: isel shares the attrs of ds
    return out


def rms_after_settle(ds, point: float | None = None, vehicle: int = 1, variable: str = "carbody_acceleration") -> float:
    """R.m.s. (about its mean) of a car body output of a result after ``output.settle``.

    Parameters
    ----------
    ds : xarray.Dataset
        A result (:func:`railvti.simulate` or :func:`railvti.results.read_result`).
    point : float, optional
        Car body point (m from the rear end); default the first output point (L/2 by default).
    vehicle : int
        Vehicle number (1 = front).
    variable : str
        ``carbody_acceleration`` (m/s^2, default) or ``carbody_displacement``.
    """
    da = after_settle(ds)[variable].sel(vehicle=vehicle)
    da = da.isel(carbody_point=0) if point is None else da.sel(carbody_point=point)
    a = np.asarray(da.values, dtype=float)
    return float(np.sqrt(np.mean((a - a.mean()) ** 2)))


def comfort_table(ds: xr.Dataset) -> list[dict]:
    """Comfort indices of every vehicle and car body point of a result, after ``settle``.

    Returns an empty list when the record after ``settle`` is shorter than one 5 s
    EN 12299 block.  Each row holds ``vehicle``, ``carbody_point`` and the keys of
    :func:`railvti.comfort.comfort_indices`.
    """
    from .comfort import comfort_indices

    t = ds.time.values
    if t.size < 3:
        return []
    dt = float(t[1] - t[0])
    acc = after_settle(ds).carbody_acceleration
    if acc.sizes["time"] * dt < MIN_COMFORT_RECORD:
        return []
    rows = []
    for vehicle in ds.vehicle.values:
        for point in ds.carbody_point.values:
            a = acc.sel(vehicle=vehicle, carbody_point=point).values
            rows.append({"vehicle": int(vehicle), "carbody_point": float(point), **comfort_indices(a, dt)})
    return rows


def simulate(scenario: Scenario) -> xr.Dataset:
    """Run ``scenario`` and return its results as an :class:`xarray.Dataset`.

    Variables, coordinates, units and attributes follow ``docs/scenario.md``; the summary
    figures are in ``ds.attrs`` (over every step after ``output.settle``).

    Raises
    ------
    railvti.integrate.RunawayError
        If the integration blows up.
    """
    return to_dataset(scenario, run(scenario))


def write_result(ds: xr.Dataset, path: str | Path) -> Path:
    """Write ``ds`` to NetCDF (h5netcdf) atomically; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    os.close(fd)
    try:
        ds.to_netcdf(tmp, engine="h5netcdf")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def read_result(path: str | Path) -> xr.Dataset:
    """Open a result file written by :func:`write_result` (loaded into memory)."""
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        return ds.load()
