"""Where a sweep's results live: the location decides the store.

- a path or URL ending in ``.zarr``, or any fsspec URL (``s3://bucket/sweep.zarr``,
  ``gs://...``, ``memory://...``): a Zarr v3 store (:mod:`wallchaos.sweep.zarr_store`),
  which ``xarray.open_zarr`` opens by itself, lazily, and which Dask workers write to
  without a shared file system;
- any other path: a folder of netCDF chunk files (:mod:`wallchaos.sweep.store`), for
  stores made before the Zarr one and for readers that want one plain file per chunk.

docs/sweeps.md says which to use when.
"""

from __future__ import annotations

import xarray as xr

from wallchaos.sweep.store import Store, open_netcdf_store
from wallchaos.sweep.zarr_store import ZarrStore, is_zarr_location, open_zarr_store

__all__ = ["open_store", "store_class"]


def store_class(location) -> type:
    """:class:`~wallchaos.sweep.zarr_store.ZarrStore` or :class:`~wallchaos.sweep.store.Store` for a location."""
    return ZarrStore if is_zarr_location(location) else Store


def open_store(location, *, storage_options: dict | None = None) -> xr.Dataset:
    """The results in a finished store, laid out like :func:`~wallchaos.sweep.run_grid`'s.

    Parameters
    ----------
    location : str or Path
        The store (``wallchaos sweep ... --out LOCATION``, ``run_sweep(spec, LOCATION)`` or
        ``run_grid(..., store=LOCATION)``): a ``.zarr`` path or a URL, or a netCDF-chunk folder.
    storage_options : dict, optional
        For a URL: options of its fsspec file system (e.g. ``{"endpoint_url": ...}`` for S3).

    Returns
    -------
    xarray.Dataset
        From a Zarr store, lazy: Dask arrays chunked as the store, read only when used
        (text variables, a label per run, are read at once). Its store attributes
        (``sweep_*``: the manifest, spec hash, chunk shape) are left out, so that the Dataset
        equals the one computed in memory; ``xarray.open_zarr`` shows them. From a
        netCDF-chunk folder, in memory, every chunk read and checked.

    An incomplete store is refused, saying to run the same sweep command again to finish it
    (a netCDF-chunk store with a damaged file too; a Zarr store's chunks are verified when
    a sweep resumes it). Modules listed in the spec's ``imports`` are imported.
    """
    if is_zarr_location(location):
        return open_zarr_store(location, storage_options)
    return open_netcdf_store(location)
