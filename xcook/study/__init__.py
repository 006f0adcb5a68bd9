"""Studies (``xcook study``): a population of simulated participants (``population``), one
participant's episode (``participant``), executors (``executor``: processes, Dask), the measures
and CSV files (``results``), statistics (``stats``, ``analysis``), figures, the report, recorded
logs (``logs``) and sweeps (``sweep``); ``study`` chains them."""
