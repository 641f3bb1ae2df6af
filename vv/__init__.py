"""V&V harness: Monte-Carlo campaigns of the traverse loop under injected cost noise.

``vv.campaign.load_campaign`` reads a campaign; ``vv.runner.run_campaign`` runs it (local
processes or a Dask cluster) and checks its bounds (``vv.bounds``);
``vv.report.write_report`` writes report.json, report.html and the PNGs (``vv.plots``).
The traverse loop itself is ``vv.loop`` (batched and scalar), its worlds ``vv.worlds``.
The CLI verb is ``rstar vv run`` (``rstar_exec/cli_vv.py``).
"""
