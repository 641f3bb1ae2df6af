"""V&V harness: Monte-Carlo campaigns of the traverse loop under injected cost noise.

``vv.campaign.load_campaign`` reads a campaign; ``vv.runner.run_campaign`` runs it (local
processes or a Dask cluster) and checks its bounds (``vv.bounds``);
``vv.report.write_report`` writes report.json, report.html (``vv.page``) and the PNGs
(``vv.plots``) into a fresh folder; ``vv.versions`` names what produced them.
The traverse loop itself is ``vv.loop`` (batched and scalar), its worlds ``vv.worlds``.
The CLI verb is ``rstar vv run`` (``rstar_exec/cli_vv.py``).
"""
