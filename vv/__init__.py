"""V&V harness: Monte-Carlo campaigns of the traverse loop under injected cost noise.

``load_campaign`` reads a campaign; ``run_campaign`` runs it (local processes or a Dask
cluster) and checks its bounds; ``write_report`` writes report.json, report.html and the
PNGs. The CLI verb is ``rstar vv run`` (``rstar_exec/cli_vv.py``).
"""
