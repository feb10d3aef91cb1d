"""What a flight's or a campaign's results mean, below both ``montecarlo/`` and ``analysis/``:
the requirement a run is judged by (:mod:`.requirement`) and the statistics of a campaign
(:mod:`.stats`: success interval, runs needed, failure counts)."""
