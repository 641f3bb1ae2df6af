"""The sequence executive: runs a validated plan on a plant (seed 002, Algorithm 1).

Public API::

    from rstar_exec.executive.session import SolRequest, open_state, run_sol
    report = run_sol(plan=plan, dictionary=d, graph=g, request=req,
                     loaded=open_state(state_path, d.sha256), make_plant=factory)
    report.exit_code, report.summary, report.out_dir

The functional core is :mod:`decisions` and :mod:`faults`; the shell is :mod:`runner`
(primitives, fault response), :mod:`handlers` (closed dispatch by category and
mnemonic) and :mod:`session` (state, files, resume).
"""
