"""The coupler's check log: one HDF5 row per exchange, units as attributes."""
import time

import numpy as np


CHECK_UNITS = {"interval": "1", "time": "s", "n": "1", "n_located": "1", "n_lost": "1", "n_near": "1",
               "v_particles": "m^3", "v_solid_cells": "m^3", "v_dropped": "m^3",
               "p_particles": "N", "p_gas": "N", "p_residual": "1",
               "dem_impulse": "N s", "t_compute": "s",
               # --mode hit: the gas state at the exchange
               "gas_momentum": "kg m/s", "gas_time": "s", "gas_energy": "m^2/s^2",
               "gas_dissipation": "m^2/s^3"}
GAS_KEYS = ("gas_momentum", "gas_time", "gas_energy", "gas_dissipation")


# the buffered rows go to the file at least this often (s): a flush of the 13 datasets costs the
# coupler 2-3 ms of CPU on the cores the DEM and the gas step share (docs/tribocoupler.md)
FLUSH_EVERY = 5.0


class CheckLog:
    """One row per exchange; rows are buffered and written at least every
    FLUSH_EVERY s and at the end (also when the run is aborted)."""

    def __init__(self, path):
        self.f = None
        self.ds = {}
        self.rows = 0
        self.buf = []
        self.last_flush = time.time()
        if path:
            import h5py
            self.f = h5py.File(path, "w")

    def write(self, k, t, chk, impulse, twall):
        if self.f is None:
            return
        self.buf.append({"interval": k, "time": t, "n": chk["n"], "n_located": chk["n_located"],
                         "n_lost": chk["n_lost"], "v_particles": chk["v_particles"],
                         "v_solid_cells": chk["v_solid_cells"], "v_dropped": chk["v_dropped"],
                         "p_particles": chk["p_particles"], "p_gas": chk["p_gas"],
                         "p_residual": chk["p_residual"], "dem_impulse": impulse,
                         "t_compute": twall, **{g: chk[g] for g in GAS_KEYS + ("n_near",) if g in chk}})
        if time.time() - self.last_flush > FLUSH_EVERY:
            self.flush()

    def flush(self):
        if self.f is None or not self.buf:
            return
        m = len(self.buf)
        for key in self.buf[0]:
            val = np.array([np.asarray(r[key], float) for r in self.buf])
            ds = self.ds.get(key)
            if ds is None:
                ds = self.ds[key] = self.f.create_dataset(key, shape=(0,) + val.shape[1:],
                                                          maxshape=(None,) + val.shape[1:], dtype="f8")
                ds.attrs["units"] = CHECK_UNITS.get(key, "unknown")
            ds.resize(self.rows + m, axis=0)
            ds[self.rows:] = val
        self.rows += m
        self.buf = []
        self.f.flush()
        self.last_flush = time.time()

    def close(self):
        if self.f is not None:
            self.flush()
            self.f.close()
            self.f = None
            self.ds = {}
