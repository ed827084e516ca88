"""The experiment framework: Hydra configs, grids, the Parquet store, reports, studies.
It imports the physics (:mod:`catstudy.catenary`, :mod:`catstudy.dynamics`); never the reverse."""
