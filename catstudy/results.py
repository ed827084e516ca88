"""Read the Parquet result store: ``load(path, **filters) -> pandas.DataFrame``; a store or
a ``sweep.parquet`` written before a column was renamed reads under the current names
(``current_names(pd.read_parquet(path))`` for the latter; the mapping is ``RENAMED``)."""
from .framework.names import RENAMED, current_names
from .framework.store import load, load_timeseries

__all__ = ["RENAMED", "current_names", "load", "load_timeseries"]
