"""Gen3 rigid-body dynamics from Python: srl_gym vs MuJoCo vs Pinocchio (same as ``srl-gym bench dynamics``).

Usage: ``python benchmarks/bench_dynamics.py [--json FILE]``; the implementation lives in
:mod:`srl_gym.bench.dynamics` so the installed ``srl-gym`` command can run it too.
"""

from srl_gym.bench.dynamics import main

if __name__ == "__main__":
    raise SystemExit(main())
