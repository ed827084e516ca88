"""Read the Parquet result store: ``load(path, **filters) -> pandas.DataFrame``."""
from .framework.store import load, load_timeseries

__all__ = ["load", "load_timeseries"]
